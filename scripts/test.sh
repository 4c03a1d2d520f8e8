#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds everything and runs every test
# (Catch2 through CTest, the Python binding tests, the headless Blender tests), then the
# native tests again under AddressSanitizer and UndefinedBehaviorSanitizer (build-san/).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
cd "$root/build"
ctest -j "$(nproc)" --output-on-failure --no-tests=error "$@"
bash "$root/scripts/sanitize.sh"
