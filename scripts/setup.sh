#!/usr/bin/env bash
# Installs every Debian package NURBS Atlas needs, only those missing, and Blender 4.5 and 5.0
# as Python modules for the tests (the Python package index's bpy). Idempotent.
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
  python3-venv
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Blender 4.5 LTS and 5.0 as Python modules (pip's bpy, built for Python 3.11, numpy < 2), in
# virtual environments of Debian's /usr/bin/python3 under venv/: the Blender tests run on them
# too (tests/CMakeLists.txt finds them). The only packages not from Debian, and only for tests.
root="$(cd "$(dirname "$0")/.." && pwd)"
for version in 4.5.18 5.0.1; do
  venv="$root/venv/bpy-$version"
  if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import bpy, numpy" 2>/dev/null; then
    continue
  fi
  echo "setup: Blender $version as a Python module into $venv" >&2
  rm -rf "$venv"
  /usr/bin/python3 -m venv "$venv"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check "bpy==$version" "numpy<2" 2>&1 \
    | grep -v "^WARNING: Location" >&2 || true
  "$venv/bin/python" -c "import bpy, numpy" || { echo "setup: bpy $version did not install" >&2; exit 1; }
done
