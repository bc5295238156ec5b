#!/usr/bin/env bash
# The main job of the README: installs what is missing, builds, trains the shape and texture
# models on ../shared/data/300w-train and prints their summary and figures.
set -euo pipefail
cd "$(dirname "$0")/.."
data="${FACETRACK_DATA:-../shared}"
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p out
build/bin/ft-train --data "$data/data/300w-train" --out out/face68.ftm
build/bin/ft-inspect out/face68.ftm --figures out/figures
