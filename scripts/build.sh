#!/usr/bin/env bash
# Configures and builds everything into build/ (Release, Ninja). Used by test.sh and demo.sh.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
/usr/bin/cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DPython_EXECUTABLE=/usr/bin/python3 "$@" >"$root/build.log" 2>&1 || { cat "$root/build.log"; exit 1; }
/usr/bin/cmake --build "$root/build" -j "$(nproc)" >>"$root/build.log" 2>&1 || { tail -n 60 "$root/build.log"; exit 1; }
