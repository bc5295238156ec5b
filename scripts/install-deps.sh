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
  clang libclang-rt-dev libomp-dev locales
)

# A comma-decimal locale for the locale test (tests/core/test_locale.cpp), generated once.
comma_locale() {
  locale -a 2>/dev/null | grep -qiE '^de_DE\.utf-?8$' && return 0
  echo "install-deps: generating the de_DE.UTF-8 locale"
  "${sudo_cmd[@]}" localedef -i de_DE -f UTF-8 de_DE.UTF-8
}

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
comma_locale
