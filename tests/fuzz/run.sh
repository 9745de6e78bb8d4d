#!/usr/bin/env bash
# Coverage-guided fuzzing of the engine's parsers for a bounded time (libFuzzer, clang, with
# AddressSanitizer and UBSan). New inputs that add coverage are merged into the kept corpus
# (tests/fuzz/corpus/<target>/, replayed by ctest as a regression test); a crash leaves its
# reproducer in build-fuzz/artifacts/ and makes this script fail.
#   usage: tests/fuzz/run.sh [SECONDS_PER_TARGET]   (default 30)
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
seconds=${1:-30}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCULSM_CUDA=OFF -DCULSM_FUZZ=ON -DCULSM_NATIVE=OFF \
  -DCULSM_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_data_file fuzz_script >/dev/null
mkdir -p build-fuzz/artifacts
for target in fuzz_data_file fuzz_script; do
  work=$root/build-fuzz/work-$target
  rm -rf "$work" && mkdir -p "$work"
  ASAN_OPTIONS=detect_leaks=1 build-fuzz/tests/fuzz/$target -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -max_len=4096 -artifact_prefix="$root/build-fuzz/artifacts/" "$work" \
    "$root/tests/fuzz/corpus/$target" "$root/tests/culsm/malformed" 2>"build-fuzz/$target.log" \
    || { tail -30 "build-fuzz/$target.log"; exit 1; }
  ASAN_OPTIONS=detect_leaks=1 build-fuzz/tests/fuzz/$target -merge=1 "$root/tests/fuzz/corpus/$target" "$work" \
    2>>"build-fuzz/$target.log"
  echo "$target: $(grep -o 'Done [0-9]* runs in [0-9]* second' "build-fuzz/$target.log" | head -1), corpus $(ls "tests/fuzz/corpus/$target" | wc -l) files"
done
