#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Rod benchmarks (bench/README.md): micro-benchmarks, hopper sizes, rod models,
# accuracy vs time. Builds what each section needs in BUILD and writes results/bench/*.csv.
#
#   bench/bench_rods.sh                    # all four sections (~20 min on 2 free cores, ~50 at load 7)
#   bench/bench_rods.sh micro hopper       # some of them (micro, hopper, models, accuracy)
#   HOPPER_SIZES="1000 10000" REPEATS=2 bench/bench_rods.sh hopper
# bench/bench_micro.sh, bench_hopper.sh, bench_models.sh, bench_accuracy.sh run one section each.
#
# Environment (defaults):
#   BUILD (build-bench), OUT (results/bench), REPEATS (3), THREADS (2: timed blocks alternate 1..THREADS)
#   micro:    MICRO_SPHERES (10000), MICRO_MIN_TIME (0.5 s per benchmark), MICRO_FILTER (all)
#   hopper:   HOPPER_SIZES ("1000 10000 100000" spheres), HOPPER_SETTLE (longest settle, 0.08 s simulated),
#             HOPPER_SETTLE_KE (0.003: the settle ends below this mean KE per rod, in m g d),
#             HOPPER_SETTLE_THREADS (1: threads of the untimed settle; the settled state is the same),
#             HOPPER_BLOCK_S (1.0 s per timed block), HOPPER_OPEN (0: closed outlet; 1: discharging),
#             STATE_DIR (out/bench_states: settled beds are cached there; empty = no cache)
#   models:   MODELS ("bumpy superposed:0.5 superposed:0.75 spherocylinder"), MODELS_RODS (1500),
#             MODELS_LENGTH_D (3: L = 3 d, so that the bumpy rod has whole spheres), MODELS_MU (0.5),
#             FRICTION_CSV (results/friction_bumpiness.csv, from the main job)
#   accuracy: ACC_ARGS (extra arguments of bench/accuracy_vs_time.py, e.g. "--seeds 2024 2025 2026" or "--variant small")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
BUILD=${BUILD:-build-bench}
OUT=${OUT:-results/bench}
REPEATS=${REPEATS:-3}
THREADS=${THREADS:-2}
STATE_DIR=${STATE_DIR-out/bench_states}
# Waiting threads spin at most about 2 ms, then sleep (as bench/bench.sh: a sleep and wake-up costs 40-80 us).
[ -z "${OMP_WAIT_POLICY:-}" ] && export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-30000}
sections=("$@")
((${#sections[@]})) || sections=(micro hopper models accuracy)
for s in "${sections[@]}"; do
  case $s in micro|hopper|models|accuracy) ;; *) echo "bench_rods.sh: unknown section '$s' (micro hopper models accuracy)" >&2; exit 2 ;; esac
done
mkdir -p "$OUT"
nice_=(nice -n 5)

configure() {
  if [ ! -f "$BUILD/CMakeCache.txt" ]; then
    "${nice_[@]}" cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
  fi
}
build() {  # targets...
  configure
  "${nice_[@]}" cmake --build "$BUILD" -j2 --target "$@" >/dev/null
}

for s in "${sections[@]}"; do
  echo "=== bench_rods: $s ==="
  case $s in
    micro)
      if ! [ -f /usr/lib/x86_64-linux-gnu/cmake/benchmark/benchmarkConfig.cmake ] && ! dpkg -s libbenchmark-dev >/dev/null 2>&1; then
        sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_=sudo
        $sudo_ apt-get install -y libbenchmark-dev
        [ -f "$BUILD/CMakeCache.txt" ] && "${nice_[@]}" cmake "$BUILD" >/dev/null  # find it now
      fi
      build bench_micro
      filter=()
      [ -n "${MICRO_FILTER:-}" ] && filter=(--benchmark_filter="$MICRO_FILTER")
      RODEM_MICRO_SPHERES=${MICRO_SPHERES:-10000} "${nice_[@]}" "$BUILD/bench/bench_micro" \
        --benchmark_min_time="${MICRO_MIN_TIME:-0.5}" --benchmark_repetitions="$REPEATS" \
        --benchmark_report_aggregates_only=true "${filter[@]}" \
        --benchmark_out="$OUT/micro.csv.tmp" --benchmark_out_format=csv
      mv "$OUT/micro.csv.tmp" "$OUT/micro.csv"
      python3 bench/micro_table.py "$OUT/micro.csv" "$OUT/micro.md"
      echo "wrote $OUT/micro.csv, $OUT/micro.md (medians)"
      ;;
    hopper)
      build bench_hopper
      sizes=$(tr ' ' ',' <<<"${HOPPER_SIZES:-1000 10000 100000}")
      "${nice_[@]}" "$BUILD/bench/bench_hopper" sizes="$sizes" repeats="$REPEATS" threads="$THREADS" \
        ${HOPPER_SETTLE:+settle=$HOPPER_SETTLE} ${HOPPER_SETTLE_KE:+settle_ke=$HOPPER_SETTLE_KE} settle_threads="${HOPPER_SETTLE_THREADS:-1}" block_s="${HOPPER_BLOCK_S:-1.0}" open="${HOPPER_OPEN:-0}" \
        state_dir="$STATE_DIR" csv="$OUT/hopper.csv"
      python3 bench/hopper_table.py "$OUT/hopper.csv" "$OUT/hopper.md" \
        "$(printf 'REPEATS=%s HOPPER_SIZES="%s" HOPPER_SETTLE=%s HOPPER_SETTLE_KE=%s HOPPER_BLOCK_S=%s HOPPER_SETTLE_THREADS=%s GOMP_SPINCOUNT=%s bench/bench_rods.sh hopper' \
           "$REPEATS" "${HOPPER_SIZES:-1000 10000 100000}" "${HOPPER_SETTLE:-0.08}" "${HOPPER_SETTLE_KE:-0.003}" "${HOPPER_BLOCK_S:-1.0}" "${HOPPER_SETTLE_THREADS:-1}" "${GOMP_SPINCOUNT:-unset}")" >/dev/null
      echo "wrote $OUT/hopper.csv, $OUT/hopper.md"
      ;;
    models)
      build bench_hopper
      models=$(tr ' ' ',' <<<"${MODELS:-bumpy superposed:0.5 superposed:0.75 spherocylinder}")
      "${nice_[@]}" "$BUILD/bench/bench_hopper" models="$models" rods="${MODELS_RODS:-1500}" \
        length_d="${MODELS_LENGTH_D:-3}" repeats="$REPEATS" threads="$THREADS" ${HOPPER_SETTLE:+settle=$HOPPER_SETTLE} ${HOPPER_SETTLE_KE:+settle_ke=$HOPPER_SETTLE_KE} \
        block_s="${HOPPER_BLOCK_S:-1.0}" state_dir="$STATE_DIR" csv="$OUT/models_cost.csv" ||
        echo "bench_hopper: some model failed (exit $?): the table below lacks it"
      python3 bench/models.py "$OUT/models_cost.csv" "${FRICTION_CSV:-results/friction_bumpiness.csv}" "$OUT" \
        --mu "${MODELS_MU:-0.5}" --baseline superposed:0.5
      echo "wrote $OUT/models.csv, $OUT/models.md (raw costs: $OUT/models_cost.csv)"
      ;;
    accuracy)
      build rodem
      # shellcheck disable=SC2086
      "${nice_[@]}" python3 bench/accuracy_vs_time.py --rodem "$BUILD/rodem" --out "$OUT" ${ACC_ARGS:-}
      echo "wrote $OUT/accuracy_vs_time.csv, $OUT/accuracy_vs_time.md"
      ;;
  esac
done
