#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Every benchmark, then the result blocks of docs/performance.md regenerated:
#   1. bench/bench.sh       chute vs LAMMPS, rod-bed scaling           (results/bench/README_performance.md)
#   2. bench/bench_chute_kernel.sh  the chute probed: a kernel for single spheres only (results/bench/chute_kernel.md)
#   3. bench/bench_silo.sh  rod silo vs LIGGGHTS 3.8, 1 and 2 ways     (results/bench/silo.md)
#   4. bench/bench_threads.sh  the silo's threads, idle and beside a busy loop (results/bench/threads.md)
#   5. bench/bench_rods.sh  micro, hopper sizes, models [, accuracy]   (results/bench/{micro,hopper,models,...}.md)
#   6. bench/headline.py      the README's performance table from all of them (results/bench/headline.md)
# About 50 min on 2 idle cores (longer on a loaded machine); ACCURACY=1 adds accuracy_vs_time (~20 min);
# HOPPER_SIZES="1000 10000 100000 1000000" adds the million-sphere bed.
# Every script takes its own knobs from the environment (see each header), e.g. REPEATS, BUILD.
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD=${BUILD:-build-bench}  # one build for every script (bench.sh configures and builds it)
./bench/bench.sh
./bench/bench_chute_kernel.sh
./bench/bench_silo.sh
./bench/bench_threads.sh
sections=(micro hopper models)
[ "${ACCURACY:-0}" = 1 ] && sections+=(accuracy)
./bench/bench_rods.sh "${sections[@]}"
python3 bench/headline.py results/bench
/usr/bin/python3 scripts/update_readme.py 2>/dev/null || python3 scripts/update_readme.py
