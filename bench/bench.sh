#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Benchmarks (docs/performance.md): rodem vs Debian's LAMMPS on the LAMMPS chute benchmark (alternating, one
# invocation), and the rod-bed scaling benchmark (1 vs 2 threads, three sizes). Writes
# results/bench/*.csv and results/bench/README_performance.md.
#
#   bench/bench.sh                 # everything (about 5-10 min on 2 cores)
#   REPEATS=5 CHUTE_STEPS=2000 bench/bench.sh
# Environment: REPEATS (3), CHUTE_STEPS (1000), BUILD (build-bench), SCALING_SIZES ("1000 10000 100000"),
# SCALING_STEPS (1000: steps per timed block of the rod bed, every block from the warmed-up state),
# GOMP_SPINCOUNT (30000: waiting threads spin about 2 ms, then sleep), OMP_WAIT_POLICY (unset).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
CHUTE_STEPS=${CHUTE_STEPS:-1000}
BUILD=${BUILD:-build-bench}
SCALING_SIZES=${SCALING_SIZES:-"1000 10000 100000"}
SCALING_STEPS=${SCALING_STEPS:-1000}
out=results/bench
mkdir -p "$out"
# Threads that spin without bound while they wait lose their core to the other processes of a
# shared machine (2 threads ran at 0.2-0.4x one thread so); threads that sleep at once pay
# 40-80 us of CPU per wait on this VM (a step has several). A bounded spin, then sleep: the
# waits within a step are short. OMP_WAIT_POLICY=ACTIVE or PASSIVE to measure either extreme.
[ -z "${OMP_WAIT_POLICY:-}" ] && export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-30000}

# 1. Tools (idempotent).
need=()
command -v lmp >/dev/null || need+=(lammps)
command -v liggghts >/dev/null || need+=(liggghts)
command -v hyperfine >/dev/null || need+=(hyperfine)
if ((${#need[@]})); then
  sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_=sudo
  $sudo_ apt-get install -y "${need[@]}"
fi

# 2. Build (at most 2 jobs).
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
make -C "$BUILD" -j2 bench_chute bench_scaling >/dev/null
bin="$BUILD/bench"

# 3. Chute: rodem (1 thread), LAMMPS (1 rank), rodem (2 threads), alternating, REPEATS times.
source bench/chute_common.sh
chute_workdir
chute_csv="$out/chute.csv"
echo "repeat,code,threads,steps,loop_s,sphere_steps_per_s" > "$chute_csv"
for rep in $(seq 1 "$REPEATS"); do
  for who in rodem1 lammps rodem2; do
    case $who in
      rodem1|rodem2)
        th=${who#rodem}
        OMP_NUM_THREADS=$th "$bin/bench_chute" data="$tmp/data.chute" steps="$CHUTE_STEPS" \
          ke_csv="$out/chute_ke_rodem.csv" > "$tmp/rodem.log"
        loop=$(result_field "$tmp/rodem.log" loop_s)
        rate=$(result_field "$tmp/rodem.log" sphere_steps_per_s)
        echo "$rep,rodem,$th,$CHUTE_STEPS,$loop,$rate" >> "$chute_csv" ;;
      lammps)
        lammps_chute
        # thermo rows: step atoms ke c_1 vol
        awk 'BEGIN{print "step,ke,erot"} /^ *Step/{t=1; next} /^Loop time/{t=0} t && NF==5 {print $1","$3","$4}' \
          "$tmp/lammps.log" > "$out/chute_ke_lammps.csv"
        echo "$rep,lammps,1,$CHUTE_STEPS,$loop,$rate" >> "$chute_csv" ;;
    esac
    echo "chute repeat $rep $who: $(tail -1 "$chute_csv")"
  done
done

# 4. Rod-bed scaling: 1 and 2 threads alternating inside each run.
scaling_csv="$out/scaling.csv"
rm -f "$scaling_csv"
for n in $SCALING_SIZES; do
  # The same simulated interval at every size (the beds settle, so a longer block of a small bed
  # would time a heavier stretch of its settling than a short one of a large bed).
  warm=$(python3 -c "print(max(100, min(400, int(4e7 / $n))))")
  "$bin/bench_scaling" spheres="$n" steps="$SCALING_STEPS" warmup="$warm" repeats="$REPEATS" csv="$scaling_csv" | grep -v '^RESULT'
done

# 5. Summary.
python3 bench/summary.py "$out" "$REPEATS" "$CHUTE_STEPS"
cat "$out/README_performance.md"
