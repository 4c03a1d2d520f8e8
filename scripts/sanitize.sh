#!/usr/bin/env bash
# The native tests (Catch2 and the CLI) built with AddressSanitizer and
# UndefinedBehaviorSanitizer into build-san/ and run; any finding fails. Part of
# scripts/test.sh. Open CASCADE's own process-lifetime singletons are suppressed
# (tests/sanitizers/lsan.supp); nothing of ours is.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
# Line tables only (-g1): the sanitizers' stack traces name file and line; full debug information
# would cost a third more compile time.
flags="-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
/usr/bin/cmake -S "$root" -B "$root/build-san" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-g1 \
      -DNURBS_ATLAS_PYTHON=OFF -DNURBS_ATLAS_BLENDER_TESTS=OFF -DNURBS_ATLAS_BENCH_NESTING=OFF \
      "-DCMAKE_CXX_FLAGS=$flags" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" \
      >"$root/build-san.log" 2>&1 || { cat "$root/build-san.log"; exit 1; }
/usr/bin/cmake --build "$root/build-san" -j "$(nproc)" >>"$root/build-san.log" 2>&1 || { tail -n 60 "$root/build-san.log"; exit 1; }
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
cd "$root/build-san"
# Whole-model runs of code the smaller tests already drive under the sanitizers run in the
# release build only: the threshold sweeps (several atlases per model), the teapot's 32 patches
# through both flattening solvers, and the shared CAD models read face by face and the large ones as
# atlases, refined meshes and patterns (the embedded parts and the small shared files cover the
# same code here), and the small shared models' atlases and meshes (trj3 among them: its faces
# meshed on their own grid too). Slowed down by the sanitizers they cost minutes each.
/usr/bin/ctest -j "$(nproc)" --output-on-failure --no-tests=error \
      -E "shared CAD models: every face reads|threshold decides the charts|chart count never rises with the threshold|no fold-over at any threshold|fold-free Newton reaches the fold-free paper solver|a shared CAD model as a sewing pattern|large shared CAD models|small shared CAD models|faces Open CASCADE's mesher leaves without triangles|cornetta:" "$@"
