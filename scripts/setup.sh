#!/usr/bin/env bash
# Installs every Debian package NURBS Atlas needs, only those missing. Idempotent.
# Nothing is fetched from anywhere but Debian's archive.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev pybind11-dev python3-dev python3-numpy
  catch2
  libosd-dev
  libocct-foundation-dev libocct-modeling-data-dev libocct-modeling-algorithms-dev
  libocct-data-exchange-dev libocct-visualization-dev libocct-ocaf-dev libtbb-dev
  nlohmann-json3-dev
  libpolyclipping-dev libdxflib-dev libpng-dev
  libnest2d-dev libnlopt-cxx-dev
  blender xvfb xauth
  clang libclang-rt-14-dev
  python3-matplotlib
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
