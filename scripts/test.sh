#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds everything and runs every test
# (Catch2 through CTest, the Python binding tests, the headless Blender tests), then the
# native tests again under AddressSanitizer and UndefinedBehaviorSanitizer (build-san/).
set -euo pipefail
# Debian's cmake and ctest (setup.sh installs them) by full path: a ctest wrapper earlier on
# PATH (a pip or pyenv install) can hand Blender an environment in which its Python finds no numpy.
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
cd "$root/build"
/usr/bin/ctest -j "$(nproc)" --output-on-failure --no-tests=error "$@"
bash "$root/scripts/sanitize.sh"
