#!/usr/bin/env bash
# Harder test material made from the demo video, for the animation benchmarks (docs/results.md):
# what users' webcams give rather than the demo's clean, large face.
#   small.mp4         scaled to 80% (about 61 px between the outer eye corners, from 77)
#   webcam.mp4        scaled to 85%, sensor noise, strong compression (crf 35)
#   mirrored.mp4      flipped left to right: the face's asymmetries change sides
#   mirrored-small-noisy.mp4  all three
# Usage: scripts/make-hard-videos.sh OUT_DIR   (the demo video from ${FACETRACK_DATA:-../shared})
set -euo pipefail
out="${1:?usage: scripts/make-hard-videos.sh OUT_DIR}"
data="${FACETRACK_DATA:-../shared}"
input="$data/video/talking-face.mp4"
[ -f "$input" ] || { echo "make-hard-videos: $input: not found" >&2; exit 1; }
mkdir -p "$out"
encode() {  # name filter crf
  ffmpeg -v error -y -i "$input" -vf "$2" -c:v libx264 -crf "$3" -pix_fmt yuv420p "$out/$1"
  echo "make-hard-videos: $out/$1"
}
encode small.mp4 "scale=trunc(iw*0.8/2)*2:trunc(ih*0.8/2)*2" 18
encode webcam.mp4 "scale=trunc(iw*0.85/2)*2:trunc(ih*0.85/2)*2,noise=alls=14:allf=t" 35
encode mirrored.mp4 "hflip" 18
encode mirrored-small-noisy.mp4 "hflip,scale=trunc(iw*0.8/2)*2:trunc(ih*0.8/2)*2,noise=alls=10:allf=t" 30
