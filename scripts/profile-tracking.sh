#!/usr/bin/env bash
# Instruction profile of ft-track on the demo video, one thread, by stage (docs/results.md,
# "Speed"): callgrind on the first N frames (default 300), then the stages' inclusive costs.
#
#   scripts/profile-tracking.sh [build dir (build)] [frames (300)] [output prefix (/tmp/ft-profile)]
#
# Instruction counts do not depend on the machine's load, unlike times. valgrind 3.19 (Debian 12)
# cannot execute rdtscp, which libhwy's static initialiser runs (loaded through FFmpeg's
# libjxl), so a two-function shim is preloaded in its place; nothing of facetrack's is replaced.
set -euo pipefail
build=${1:-build}
frames=${2:-300}
out=${3:-/tmp/ft-profile}
data=${FACETRACK_DATA:-../shared}
here=$(cd "$(dirname "$0")" && pwd)

shim="$out.hwy-shim.so"
cat > "$out.hwy-shim.cpp" <<'CPP'
namespace hwy { namespace platform {
double TimerResolution() { return 1e-9; }
double InvariantTicksPerSecond() { return 1e9; }
} }
CPP
printf 'HWY_0 { global: *; };\n' > "$out.hwy-shim.map"
g++ -O2 -shared -fPIC "$out.hwy-shim.cpp" -Wl,--version-script="$out.hwy-shim.map" -o "$shim"

OMP_NUM_THREADS=1 LD_PRELOAD="$shim" valgrind --tool=callgrind --callgrind-out-file="$out.callgrind" \
  "$build/bin/ft-track" --video "$data/video/talking-face.mp4" --csv "$out.csv" --threads 1 --max-frames "$frames" \
  2> "$out.valgrind.log"
python3 "$here/callgrind-stages.py" "$out.callgrind" "$frames"
