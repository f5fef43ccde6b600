#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Threads on a shared machine: the rod silo's discharge (bench/silo/, 3000 rods, STEPS steps from
# the settled fill of bench/bench_silo.sh) at 1 thread, 2 threads with the team sized at run
# time (the default), and 2 fixed threads (--fixed-threads); each on the machine as it is
# ("idle") and beside a competing CPU-bound process ("busy", one shell busy loop). The runs
# alternate, REPEATS rounds; OpenMP's waiting is left at its defaults, as a user meets it.
# Writes results/bench/threads.csv and threads.md (medians and ratios) and prints the table.
#   bench/bench_threads.sh                      # REPEATS=3 STEPS=2000, about 4 min
#   REPEATS=5 STEPS=8000 bench/bench_threads.sh
# Without a cached fill it pours one first (rodem only, about 1 min).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
STEPS=${STEPS:-2000}
BUILD=${BUILD:-build}
rodem="$root/$BUILD/rodem"
[ -x "$rodem" ] || { echo "bench_threads: build rodem first ($BUILD/rodem)" >&2; exit 2; }
source bench/silo_common.sh
silo_fill "$rodem"
end_t=$(python3 -c "print(repr($SILO_FILL_T + $STEPS * 5e-6))")
out=results/bench
mkdir -p "$out"
tmp=$(mktemp -d)
busy_pid=""
stop_busy() { [ -n "$busy_pid" ] && kill "$busy_pid" 2>/dev/null; busy_pid=""; }
trap 'stop_busy; rm -rf "$tmp"' EXIT
csv="$tmp/threads.csv"
echo "repeat,machine,config,threads,loop_s,final_state_md5" > "$csv"
configs=("1:--threads 1" "2:--threads 2" "2-fixed:--threads 2 --fixed-threads")
for r in $(seq "$REPEATS"); do
  for machine in idle busy; do
    [ "$machine" = busy ] && { sh -c 'while :; do :; done' & busy_pid=$!; }
    for c in "${configs[@]}"; do
      name=${c%%:*}; read -r -a opts <<< "${c#*:}"
      d="$tmp/run"; rm -rf "$d"
      env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT -u OMP_NUM_THREADS "$rodem" run bench/silo/silo.toml --out "$d" --quiet \
        --restart "$SILO_CKPT" --allow-unstable "${SILO_SETS[@]}" --set "simulation.duration=$end_t" "${opts[@]}"
      s=$(python3 -c "import json; print(json.load(open('$d/summary.json'))['wall_seconds'])")
      echo "$r,$machine,$name,${name%%-*},$s,$(md5sum < "$d/final_state.csv" | cut -c1-12)" >> "$csv"
      echo "round $r $machine $name loop_s=$s"
    done
    stop_busy
  done
done
cp "$csv" "$out/threads.csv.tmp" && mv "$out/threads.csv.tmp" "$out/threads.csv"
python3 - "$out/threads.csv" "$STEPS" "$REPEATS" > "$tmp/threads.md" <<'PY'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
steps, reps = sys.argv[2], sys.argv[3]
t = {}
for r in rows: t.setdefault((r['machine'], r['config']), {})[r['repeat']] = float(r['loop_s'])
same = len({r['final_state_md5'] for r in rows}) == 1
print(f"Rod silo discharge, {steps} steps, {reps} alternating rounds; loop seconds, medians; "
      f"ratio = the 1-thread time over this one, per round, median (> 1: faster than 1 thread).\n")
print("| machine | config | median loop [s] | speed vs 1 thread | runs [s] |")
print("|---|---|---|---|---|")
for m in ("idle", "busy"):
    one = t[(m, "1")]
    for c in ("1", "2", "2-fixed"):
        v = t[(m, c)]
        ratio = st.median(one[k] / v[k] for k in v)
        label = {"1": "1 thread", "2": "2 threads, team sized at run time", "2-fixed": "2 threads, fixed"}[c]
        print(f"| {m} | {label} | {st.median(v.values()):.3f} | {ratio:.2f}x | {' '.join(f'{x:.2f}' for x in v.values())} |")
print(f"\nFinal states {'identical in every run' if same else 'DIFFER between runs'} (md5 of final_state.csv).")
PY
cp "$tmp/threads.md" "$out/threads.md.tmp" && mv "$out/threads.md.tmp" "$out/threads.md"
cat "$out/threads.md"
