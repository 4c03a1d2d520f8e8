#!/usr/bin/env bash
# Makes the README's pictures (docs/images/) from the shared teapot with the built command line.
set -euo pipefail
cd "$(dirname "$0")/.."
teapot=../shared/data/models/teapot.bpt
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
build/native/nurbs-atlas atlas "$teapot" --strictness weak --out "$out/atlas" >/dev/null
build/native/nurbs-atlas pattern "$teapot" --unit-mm 50 --roll-width 900 --seam-allowance 5 --strictness weak \
  --out "$out/pattern" | grep "nested on a roll"
mkdir -p docs/images
cp "$out/atlas/atlas.png" docs/images/teapot_atlas.png
cp "$out/pattern/pattern.png" docs/images/teapot_roll.png
