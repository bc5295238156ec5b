#!/usr/bin/env bash
# Installs the Debian 12 packages facetrack builds and tests with; does nothing when they are
# all there already (so it is safe to run every time). Why each package: docs/dependencies.md.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libopencv-contrib-dev opencv-data
  libceres-dev liblinear-dev libtinygltf-dev libstb-dev nlohmann-json3-dev
  catch2 libcli11-dev libbenchmark-dev zlib1g-dev liblo-dev
  libdlib-dev libdlib-data ffmpeg
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-opencv
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
"${sudo_cmd[@]}" apt-get update -q
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
