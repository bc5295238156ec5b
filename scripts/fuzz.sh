#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, clang with -fsanitize=fuzzer,address,undefined) in
# build-fuzz/ and runs each one for SECONDS (default 60), or for N executions with --runs N, one
# after another. Seeds are made from models/ and the shared data ($FACETRACK_DATA, else ../shared)
# by make_fuzz_seeds, in a folder of this run's own (two runs may share build-fuzz/); what the
# fuzzer finds new is kept in build-fuzz/corpus/<harness>/ for the next run. A crash, a leak, an
# input slower than 20 s or one that needs more than 3 GB stops that harness with its input in
# build-fuzz/artifacts/ (replay it with build-fuzz/bin/<harness> <file>), and the script then
# exits 1. Prints each harness's executions and time at the end (docs/results.md, "Fuzzing").
#
#   scripts/fuzz.sh [SECONDS | --runs N] [HARNESS...]
set -euo pipefail
cd "$(dirname "$0")/.."
limit=(-max_total_time="${1:-60}")
what="${1:-60} s each"
if [ "${1:-}" = "--runs" ]; then
  limit=(-runs="$2")
  what="$2 executions each"
  shift
fi
shift || true
root=$PWD
build=$root/build-fuzz
data=${FACETRACK_DATA:-$root/../shared}

bash scripts/install-deps.sh
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DFACETRACK_BUILD_FUZZERS=ON -DFACETRACK_BUILD_TESTS=OFF -DFACETRACK_BUILD_APPS=OFF \
    -DFACETRACK_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" --parallel "$(nproc)" --target fuzzers

harnesses=("$@")
if [ ${#harnesses[@]} -eq 0 ]; then
  harnesses=(fuzz_model_file fuzz_face_model fuzz_animation_prior fuzz_pts fuzz_tracking_csv fuzz_results_csv
    fuzz_obj_avatar fuzz_landmark_indices fuzz_gltf_avatar)
fi

seeds=$build/seeds-$$
trap 'rm -rf "$seeds"' EXIT
if [ -d "$data/avatars/ict-face" ]; then
  "$build/bin/make_fuzz_seeds" "$data" "$root/models" "$seeds"
else
  echo "fuzz: warning: no shared data at $data (set FACETRACK_DATA): the harnesses start without seeds" >&2
fi

mkdir -p "$build/artifacts" "$build/logs"
failed=()
summary=()
for harness in "${harnesses[@]}"; do
  mkdir -p "$build/corpus/$harness" "$seeds/$harness"
  log=$build/logs/$harness.log
  echo "fuzz: $harness, $what"
  status=0
  start=$SECONDS
  nice -n 10 "$build/bin/$harness" "${limit[@]}" -timeout=20 -rss_limit_mb=3072 -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$harness-" "$build/corpus/$harness" "$seeds/$harness" \
    >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  summary+=("$(printf '%-24s %12s executions in %6d s' "$harness" "${runs:-?}" $((SECONDS - start)))")
  if [ "$status" -ne 0 ]; then
    failed+=("$harness")
    echo "fuzz: $harness FAILED (exit $status); the end of $log:" >&2
    tail -40 "$log" >&2
  fi
done

echo "fuzz: $what"
printf '  %s\n' "${summary[@]}"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: failed: ${failed[*]}" >&2
  exit 1
fi
