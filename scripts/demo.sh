#!/usr/bin/env bash
# The main job of the README: installs what is missing, builds, and tracks the demo video with
# the shipped model (models/face68.ftm, which carries the mean 3D head of the head pose) and the
# ICT avatar in one pass, writing
#   out/talking-face.csv         landmarks, head pose and 51 blendshape coefficients per frame
#   out/talking-face-overlay.mp4 the video with landmarks, pose axes and status drawn
#   out/talking-face-avatar.mp4  side by side: the video with landmarks | the animated avatar
set -euo pipefail
cd "$(dirname "$0")/.."
data="${FACETRACK_DATA:-../shared}"
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p out
build/bin/ft-track --video "$data/video/talking-face.mp4" \
  --avatar "$data/avatars/ict-face/ict-face.glb" \
  --csv out/talking-face.csv --overlay out/talking-face-overlay.mp4 --render out/talking-face-avatar.mp4
