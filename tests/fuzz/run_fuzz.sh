#!/usr/bin/env bash
# Builds a libFuzzer target with clang (libFuzzer + ASan + UBSan) and runs it for a bounded time.
# Usage: run_fuzz.sh WORK SECONDS [scene|checkpoint]. scene: the scene loader, seeded with the
# shipped scenes; checkpoint: the checkpoint's state checks and the solver's load, seeded with a
# real state. Exit 77 (CTest: skipped) when clang's fuzzer runtime is not installed; 1 when the
# fuzzer itself does not build.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-/tmp/rodem_fuzz}
seconds=${2:-20}
target=${3:-scene}
command -v clang++ > /dev/null || { echo "clang++ not installed: skipped"; exit 77; }
mkdir -p "$work/corpus_$target"
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I"$src/src"
       $(pkg-config --cflags tomlplusplus eigen3 2> /dev/null))
libs=($(pkg-config --libs tomlplusplus) -lfmt -lz -lassimp)
case "$target" in
  scene)
    cp "$src"/data/*.toml "$work/corpus_$target/" 2> /dev/null || true
    sources=("$src/tests/fuzz/scene_fuzz.cpp" "$src/src/rodem/scene/scene_toml.cpp" "$src/src/rodem/scene/scene_tables.cpp" "$src/src/rodem/scene/scene_keys.cpp" "$src/src/rodem/scene/scene_box.cpp" "$src/src/rodem/mesh/mesh_file.cpp") ;;
  checkpoint)
    sources=("$src/tests/fuzz/checkpoint_fuzz.cpp" "$src/src/rodem/scene/scene_toml.cpp" "$src/src/rodem/scene/scene_tables.cpp" "$src/src/rodem/scene/scene_keys.cpp" "$src/src/rodem/scene/scene_box.cpp" "$src/src/rodem/mesh/mesh_file.cpp" "$src/src/rodem/io/checkpoint.cpp"
             "$src/src/rodem/instantiate_3d.cpp" "$src/src/rodem/neighbor/neighbor_list.cpp" "$src/src/rodem/mass_properties.cpp" "$src/src/rodem/contact/laws.cpp"
             "$src/src/rodem/parallel/comm_serial.cpp" "$src/src/rodem/parallel/partition_serial.cpp") ;;
  *) echo "unknown target $target"; exit 2 ;;
esac
bin="$work/${target}_fuzz"
stale=0
for f in "${sources[@]}" "$src"/src/rodem/*.hpp "$src"/src/rodem/*/*.hpp "$src"/src/rodem/*/*/*.hpp; do [ "$f" -nt "$bin" ] && stale=1; done
if [ ! -x "$bin" ] || [ "$stale" = 1 ]; then
  # Skipped only where clang has no libFuzzer runtime; a fuzzer that does not build is a failure.
  echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' > "$work/probe.cpp"
  clang++ -fsanitize=fuzzer,address "$work/probe.cpp" -o "$work/probe" > /dev/null 2>&1 \
    || { echo "clang has no libFuzzer runtime here: skipped"; exit 77; }
  clang++ "${flags[@]}" "${sources[@]}" "${libs[@]}" -o "$bin" > "$work/build_$target.log" 2>&1 \
    || { tail -n 20 "$work/build_$target.log"; echo "the $target fuzzer does not build (see $work/build_$target.log)"; exit 1; }
fi
if [ "$target" = checkpoint ]; then
  RODEM_FUZZ_SEED="$work/corpus_$target/seed.state" "$bin" -runs=0 > /dev/null 2>&1 || true
fi
# Inputs that once failed (tests/fuzz/regressions/TARGET/) run first, each once.
regressions=("$src/tests/fuzz/regressions/$target"/*)
if [ -e "${regressions[0]}" ]; then
  "$bin" "${regressions[@]}" -error_exitcode=1 > "$work/regressions_$target.log" 2>&1 \
    || { tail -n 20 "$work/regressions_$target.log"; echo "a $target regression input fails"; exit 1; }
fi
# -rss_limit_mb and -timeout turn leaks of memory or time into failures.
# libFuzzer's own failure code is 77, CTest's "skipped": make every failure exit 1.
"$bin" "$work/corpus_$target" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -artifact_prefix="$work/" \
  -error_exitcode=1 -timeout_exitcode=1 \
  -print_final_stats=1 2>&1 | tail -n 12
