#!/usr/bin/env bash
# The test command of the README: installs what is missing, builds, runs every test.
# Tests that need ../shared (or $FACETRACK_DATA) skip themselves with a message without it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
ctest --output-on-failure --timeout 1200
