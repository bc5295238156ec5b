#!/usr/bin/env bash
# The test command of the README: installs what is missing, builds, runs every test.
# Tests that need ../shared (or $FACETRACK_DATA) skip themselves with a message without it.
#
#   scripts/test.sh              the Release build in build/ (what CI runs first)
#   scripts/test.sh --sanitize   every test again with AddressSanitizer and UndefinedBehaviorSanitizer,
#                                in its own build folder, build-sanitize/ (FACETRACK_SANITIZE)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
if [ "${1:-}" != "--sanitize" ]; then
  bash scripts/build.sh
  cd build
  ctest --output-on-failure --timeout 1200
  exit 0
fi

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [ ! -f build-sanitize/CMakeCache.txt ]; then
  cmake -S . -B build-sanitize -G Ninja "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACETRACK_SANITIZE=ON \
    -DFACETRACK_BUILD_BENCHMARKS=OFF
fi
cmake --build build-sanitize --parallel "$(nproc)"
# Any report fails the test that caused it: leaks at exit, undefined behaviour (the build stops
# on it), a bad access. The suppressions name third-party leaks only (tests/sanitizers/).
export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:check_initialization_order=1:abort_on_error=0
export LSAN_OPTIONS=suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd build-sanitize
ctest --output-on-failure --timeout 3600
