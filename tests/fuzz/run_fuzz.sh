#!/usr/bin/env bash
# Builds the scene-loader fuzzer with clang (libFuzzer + ASan + UBSan) and runs it for a bounded
# time from the shipped scenes as seed corpus. Exit 77 (CTest: skipped) when clang's fuzzer
# runtime is not installed.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-/tmp/rodem_fuzz}
seconds=${2:-20}
command -v clang++ > /dev/null || { echo "clang++ not installed: skipped"; exit 77; }
mkdir -p "$work/corpus"
cp "$src"/data/*.toml "$work/corpus/" 2> /dev/null || true
if [ ! -x "$work/scene_fuzz" ] || [ "$src/src/scene_toml.cpp" -nt "$work/scene_fuzz" ]; then
  clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -I"$src/src" $(pkg-config --cflags tomlplusplus 2> /dev/null) \
    "$src/tests/fuzz/scene_fuzz.cpp" "$src/src/scene_toml.cpp" $(pkg-config --libs tomlplusplus) -lfmt \
    -o "$work/scene_fuzz" > "$work/build.log" 2>&1 \
    || { echo "clang cannot build a libFuzzer binary here (see $work/build.log): skipped"; exit 77; }
fi
# -rss_limit_mb and -timeout turn leaks of memory or time into failures.
"$work/scene_fuzz" "$work/corpus" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
  -print_final_stats=1 2>&1 | tail -n 12
