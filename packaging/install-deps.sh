#!/usr/bin/env bash
# Installs the Debian 12 packages Parallax needs to build, test and run.
# Idempotent: packages already present are skipped; nothing is done when all are there.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build ccache pkg-config file
  libopencv-dev libopencv-contrib-dev libeigen3-dev libceres-dev libsqlite3-dev libexiv2-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libtbb-dev libnanoflann-dev
  libxxhash-dev libjpeg-dev libpng-dev libtiff-dev zlib1g-dev libcgal-dev libopenmesh-dev libassimp-dev libopen3d-dev
  meshlab blender python3-numpy assimp-utils
  qtbase5-dev libvtk9-dev libvtk9-qt-dev libosmesa6-dev
  xvfb xauth libgl1-mesa-dri fonts-dejavu-core
  colmap
  clang libclang-rt-14-dev
  slurm-wlm munge
)

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
