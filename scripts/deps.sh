#!/usr/bin/env bash
# Installs the Debian 12 packages semesh needs, if any is missing (docs/dependencies.md
# says why each one is there). Uses sudo when not run as root.
#   scripts/deps.sh              build, demo and tests
#   scripts/deps.sh --training   also what retraining the stand-in segmentation model needs
#                                (tools/segmodel: python3-torch, python3-opencv, python3-onnx)
set -euo pipefail
training=0
for a in "$@"; do
  case "$a" in
    --training) training=1 ;;
    *) echo "usage: scripts/deps.sh [--training]" >&2; exit 2 ;;
  esac
done
packages=(
  g++ cmake make pkg-config
  libeigen3-dev libboost-dev libboost-filesystem-dev libyaml-cpp-dev nlohmann-json3-dev
  libcli11-dev libtbb-dev libopencv-dev libpcl-dev libvtk9-dev libembree-dev
  libpng-dev libjpeg62-turbo-dev zlib1g-dev libdeflate-dev
  librosbag-storage-dev libsensor-msgs-dev libstd-msgs-dev
  libmeshoptimizer-dev libopen3d-dev
  xvfb libgl1-mesa-dri
  slurm-wlm munge
  pybind11-dev python3-dev
  clang libclang-rt-14-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js + npm run the USD test's independent reader (three.js); any Node >= 18 will do,
# so an existing one (e.g. from NodeSource) is kept.
command -v node > /dev/null && command -v npm > /dev/null || missing+=(nodejs npm)
# python3-open3d and python3-numpy are the PLY and distance tests' independent references;
# python3-pytest runs the Python API's tests, python3-matplotlib its example's plot.
python_packages=(python3-open3d python3-numpy python3-pytest python3-matplotlib)
[ "$training" -eq 0 ] || python_packages+=(python3-torch python3-opencv python3-onnx)
for p in "${python_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "semesh: installing Debian packages: ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
