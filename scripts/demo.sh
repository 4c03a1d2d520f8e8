#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs NURBS Atlas on its
# embedded demo model. Results go to out/demo/ (or the folder given as $1).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/out/demo}"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
"$root/build/native/nurbs-atlas" demo --out "$out"
"$root/build/native/nurbs-atlas" atlas demo --out "$out"
echo "results in $out"
