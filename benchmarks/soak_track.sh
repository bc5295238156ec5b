#!/usr/bin/env bash
# Soak test of ft-track --avatar (docs/results.md, "Long runs"): the demo video concatenated to
# MINUTES minutes (default 20; made with ffmpeg in a temporary folder that is removed at the end),
# tracked and retargeted in one pass, with ft-track's resident memory (VmRSS) read each time it
# reports a tenth of the video done (its progress lines on stderr: minute 2, 4, ..., 20 of a
# 20-minute video). Prints the samples, the peak (VmHWM) and the growth from the first tenth
# (minute 2) to the largest later sample; exits 1 when that growth is 5% or more, or when
# ft-track fails. (The last line comes as the run ends, after its buffers are freed, so the
# largest sample, not the last, is the fair measure.)
#
#   benchmarks/soak_track.sh [BUILD_DIR] [MINUTES]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
minutes=${2:-20}
data=${FACETRACK_DATA:-../shared}
demo=$data/video/talking-face.mp4
avatar=$data/avatars/ict-face/ict-face.glb
for file in "$demo" "$avatar" "$build/bin/ft-track"; do
  [ -e "$file" ] || { echo "soak: $file not found (build first; set FACETRACK_DATA for the shared data)" >&2; exit 1; }
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "soak: making a ${minutes}-minute video from $demo"
ffmpeg -v error -stream_loop -1 -i "$demo" -t $((minutes * 60)) -c copy "$work/long.mp4"
frames=$(ffprobe -v error -count_packets -select_streams v:0 -show_entries stream=nb_read_packets -of csv=p=0 \
  "$work/long.mp4")
echo "soak: $frames frames; ft-track --avatar $avatar"

mkfifo "$work/progress"
start=$(date +%s)
"$build/bin/ft-track" --video "$work/long.mp4" --avatar "$avatar" --csv "$work/long.csv" 2>"$work/progress" &
pid=$!
samples=()
peak_kb=0
printf '%8s %10s %10s\n' "minute" "frames" "RSS MB"
while IFS= read -r line; do
  case "$line" in
    frames:*/*)
      done_frames=${line#frames: }
      done_frames=${done_frames%%/*}
      rss_kb=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
      hwm_kb=$(awk '/^VmHWM:/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
      [ "$done_frames" -gt 1 ] && [ -n "$rss_kb" ] || continue
      [ -n "$hwm_kb" ] && [ "$hwm_kb" -gt "$peak_kb" ] && peak_kb=$hwm_kb
      samples+=("$rss_kb")
      awk -v f="$done_frames" -v n="$frames" -v m="$minutes" -v r="$rss_kb" \
        'BEGIN { printf "%8.1f %10d %10.1f\n", m * f / n, f, r / 1024 }'
      ;;
    *error*) echo "$line" >&2 ;;
  esac
done <"$work/progress"
status=0
wait "$pid" || status=$?
seconds=$(($(date +%s) - start))
if [ "$status" -ne 0 ] || [ ${#samples[@]} -lt 2 ]; then
  echo "soak: ft-track failed (exit $status)" >&2
  exit 1
fi
rows=$(($(wc -l <"$work/long.csv") - 1))
first=${samples[0]}
largest=$first
for sample in "${samples[@]:1}"; do [ "$sample" -gt "$largest" ] && largest=$sample; done
awk -v a="$first" -v b="$largest" -v p="$peak_kb" -v rows="$rows" -v s="$seconds" -v m="$minutes" 'BEGIN {
  growth = 100 * (b - a) / a
  printf "soak: %d rows in %d s; RSS %.1f MB at minute %.1f, at most %.1f MB after it (growth %+.2f%%), peak %.1f MB\n",
         rows, s, a / 1024, m / 10, b / 1024, growth, p / 1024
  exit (growth < 5 ? 0 : 1)
}' || { echo "soak: memory grew 5% or more" >&2; exit 1; }
