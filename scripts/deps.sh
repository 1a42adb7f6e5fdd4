#!/usr/bin/env bash
# Installs lfcvr's build and test dependencies from Debian 12's archive, once: packages
# that are already installed are not asked for again, so a second run costs nothing.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libvtk9-dev qtbase5-dev libglm-dev libtiff-dev libpng-dev
  libcli11-dev nlohmann-json3-dev libgtest-dev
  xvfb xauth libgl1-mesa-dri
  libopenmpi-dev openmpi-bin
  python3-numpy python3-tifffile python3-skimage libtiff-tools
  chromium  # headless: the test that opens `lfcvr report`'s page in a browser
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
sudo=""
[ "$(id -u)" -eq 0 ] || sudo=sudo
echo "installing: ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
