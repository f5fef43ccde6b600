#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Lees-Edwards shear box of 1e4 spheres vs the packed 1e4-sphere hopper bed: ns per sphere-step,
# 1 and 2 threads, blocks alternating in one process (bench/shear.cpp, docs/shear.md).
#   bench/bench_shear.sh                 # REPEATS=3 SPHERES=10000 BUILD=build-bench OUT=results/bench
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
BUILD=${BUILD:-build-bench}
OUT=${OUT:-results/bench}
[ -z "${OMP_WAIT_POLICY:-}" ] && export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-30000}
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  nice -n 5 cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
fi
nice -n 5 cmake --build "$BUILD" -j2 --target bench_shear >/dev/null
mkdir -p "$OUT"
"$BUILD/bench/bench_shear" spheres="${SPHERES:-10000}" repeats="${REPEATS:-3}" threads="${THREADS:-2}" \
  block_s="${BLOCK_S:-1.0}" csv="$OUT/shear.csv" | tee "$OUT/shear.log"
echo "wrote $OUT/shear.csv"
