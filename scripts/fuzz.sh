#!/usr/bin/env bash
# Fuzzing (not part of the tests): builds the libFuzzer targets with clang,
# AddressSanitizer and UndefinedBehaviorSanitizer into build-fuzz/ and runs each for
# SECONDS (default 60) on the seed corpus in tests/fuzz/corpus/. A crash writes
# crash-* into build-fuzz/ and fails; turn it into a regression test.
#   bash scripts/fuzz.sh [SECONDS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
flags="-O1 -g -fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
CXX=clang++ CC=clang /usr/bin/cmake -S "$root" -B "$root/build-fuzz" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
      -DNURBS_ATLAS_FUZZ=ON -DNURBS_ATLAS_TESTS=OFF -DNURBS_ATLAS_PYTHON=OFF -DNURBS_ATLAS_CAD=OFF -DNURBS_ATLAS_SUBD=OFF \
      "-DCMAKE_CXX_FLAGS=$flags" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" >"$root/build-fuzz.log" 2>&1 \
  || { cat "$root/build-fuzz.log"; exit 1; }
/usr/bin/cmake --build "$root/build-fuzz" -j "$(nproc)" --target fuzz_bpt fuzz_model >>"$root/build-fuzz.log" 2>&1 \
  || { tail -n 60 "$root/build-fuzz.log"; exit 1; }
cd "$root/build-fuzz"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for target in bpt model; do
  mkdir -p "corpus_$target"
  ./tests/fuzz/fuzz_$target -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
      "corpus_$target" "$root/tests/fuzz/corpus/$target"
done
