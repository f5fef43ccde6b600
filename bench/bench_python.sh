#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Stepping from Python against `rodem run` on the rod silo discharge (bench/silo/README.md):
# from the same settled fill (3000 rods of 11 spheres), STEPS steps as `rodem run --restart` and
# as `sim.step(STEPS)` of the Python module, alternating, REPEATS times, one thread, both final
# states compared byte for byte. Then step(1) called STEP1 times against one step(STEP1), a
# view of 1e5 bodies, and step(STEP1) with record_contacts on against off. Writes
# results/bench/python.csv and results/bench/python.md.
#
#   bench/bench_python.sh                       # REPEATS=3 STEPS=8000 STEP1=2000; ~5 min + the fill (~4 min, reused)
#   BASELINE=other/rodem bench/bench_python.sh  # also times another rodem binary in each repeat
# Environment: REPEATS, STEPS, STEP1, BUILD (build), NICE (5), BASELINE (none). The runs of a
# repeat alternate their order (command line first in odd repeats, Python first in even ones).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
STEPS=${STEPS:-8000}
STEP1=${STEP1:-2000}
BUILD=${BUILD:-build}
NICE=${NICE:-5}
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
nice -n "$NICE" cmake --build "$BUILD" -j2 --target rodem rodem_python >/dev/null
rodem="$root/$BUILD/rodem"
export PYTHONPATH="$root/$BUILD/python" OMP_NUM_THREADS=1
out=results/bench
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The fill of bench/bench_silo.sh (3000 rods poured at 60 000 rods/s, settled to 0.12 s, the
# outlet plate removed then), kept in results/bench/python_fill/KEY.
DT=5e-6 FILL_STEPS=24000
fill_t=$("$PY" -c "print(repr($FILL_STEPS * $DT))")
end_t=$("$PY" -c "print(repr(($FILL_STEPS + $STEPS) * $DT))")
scene="$root/bench/silo/silo.toml"
sets=(--set "source.0.rate=60000.0" --set "source.0.stop=0.05"
      --set "source.0.region_min=[-0.0145, -0.0145, 0.0285]" --set "source.0.region_max=[0.0145, 0.0145, 0.0915]"
      --set "wall.8.remove_at=$fill_t")
key=$(cat bench/silo/silo.toml | sha1sum | cut -c1-10)-f$FILL_STEPS
fill="$out/python_fill/$key"
ckpt="$fill/checkpoints/$("$PY" -c "print(f't_{$fill_t:011.6f}.ckpt')")"
if [ ! -f "$ckpt" ]; then
  echo "bench_python: rodem fill, $FILL_STEPS steps"
  rm -rf "$fill"
  nice -n "$NICE" "$rodem" run "$scene" --out "$fill" --quiet --threads 1 --allow-unstable "${sets[@]}" \
    --set "simulation.duration=$fill_t" --set "output.checkpoint_every=$fill_t"
fi

# seconds: the stepping's wall time (rodem run's loop time, the step call's); cpu_s: the CPU time of
# the whole process (/usr/bin/time; Python's includes starting the interpreter and NumPy), less
# sensitive to other jobs taking the cores; for the step(1) rows, the step calls' own CPU time.
csv="$tmp/python.csv"
echo "repeat,what,steps,seconds,cpu_s" > "$csv"
timed=()
[ -x /usr/bin/time ] && timed=(/usr/bin/time -f "%U %S" -o "$tmp/time.txt")
cpu() { [ -s "$tmp/time.txt" ] && "$PY" -c "u, s = map(float, open('$tmp/time.txt').read().split()[-2:]); print(round(u + s, 3))" || echo nan; rm -f "$tmp/time.txt"; }
cli() {  # binary what: one `rodem run --restart`, its loop time appended
  rm -rf "$tmp/cli"
  nice -n "$NICE" "${timed[@]}" "$1" run "$scene" --out "$tmp/cli" --quiet --threads 1 --allow-unstable --restart "$ckpt" \
    "${sets[@]}" --set "simulation.duration=$end_t" --set "output.checkpoint_every=0"
  cli_s=$("$PY" -c "import json; print(json.load(open('$tmp/cli/summary.json'))['wall_seconds'])")
  echo "$rep,$2,$STEPS,$cli_s,$(cpu)" >> "$csv"
  echo "bench_python: repeat $rep: $2 $cli_s s"
}
py() {
  line=$(nice -n "$NICE" "${timed[@]}" "$PY" bench/python_step.py silo "$scene" "$ckpt" "$end_t" "$STEPS" "$tmp/py.csv" "${sets[@]}")
  py_s=$(sed 's/.*step_s=\([^ ]*\).*/\1/' <<< "$line")
  echo "$rep,python_step,$STEPS,$py_s,$(cpu)" >> "$csv"
  echo "bench_python: repeat $rep: sim.step($STEPS) $py_s s"
}
same() { cmp -s "$tmp/py.csv" "$tmp/cli/final_state.csv" || { echo "bench_python: final states differ ($1)"; exit 1; }; }
for rep in $(seq 1 "$REPEATS"); do
  if ((rep % 2)); then cli "$rodem" rodem_run; py; else py; cli "$rodem" rodem_run; fi
  same rodem_run
  if [ -n "${BASELINE:-}" ]; then cli "$BASELINE" baseline_run; same baseline_run; fi
  line=$(nice -n "$NICE" "$PY" bench/python_step.py step1 "$scene" "$ckpt" "$end_t" "$STEP1" "${sets[@]}")
  echo "bench_python: repeat $rep: $line"
  grep -q "same_state=True" <<< "$line" || { echo "bench_python: step(1) loop differs from step(n)"; exit 1; }
  for k in chunk loop; do
    echo "$rep,step_${k},$STEP1,$(sed "s/.*${k}_s=\([^ ]*\).*/\1/" <<< "$line"),$(sed "s/.*${k}_cpu=\([^ ]*\).*/\1/" <<< "$line")" >> "$csv"
  done
done
views=$(nice -n "$NICE" "$PY" bench/python_step.py views 100000)
echo "bench_python: $views"
record=$(nice -n "$NICE" "$PY" bench/python_step.py record "$scene" "$ckpt" "$end_t" "$STEP1" "${sets[@]}")
echo "bench_python: $record"
mv "$csv" "$out/python.csv.tmp" && mv "$out/python.csv.tmp" "$out/python.csv"
"$PY" - "$out/python.csv" "$views" "$record" <<'PY' > "$out/python.md.tmp"
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def med(what, col="seconds"):
    return statistics.median(float(r[col]) for r in rows if r["what"] == what)
def by_repeat(col="seconds"):
    by = {}
    for r in rows:
        by.setdefault(r["repeat"], {})[r["what"]] = float(r[col])
    return by
def ratios(a, b, col="seconds"):
    return [v[a] / v[b] for v in by_repeat(col).values()]
def line(label, rs):
    return f"{label} per repeat: {', '.join(f'{r:.3f}' for r in rs)}; median {statistics.median(rs):.3f}."
steps = next(r["steps"] for r in rows if r["what"] == "python_step")
n1 = next(r["steps"] for r in rows if r["what"] == "step_loop")
rs = ratios("python_step", "rodem_run")
ls = ratios("step_loop", "step_chunk")
print(f"| silo discharge, {steps} steps, 1 thread | median wall [s] | median process CPU [s] |\n|---|---|---|")
print(f"| `rodem run --restart` (loop time) | {med('rodem_run'):.2f} | {med('rodem_run', 'cpu_s'):.2f} |")
print(f"| `sim.step({steps})` | {med('python_step'):.2f} | {med('python_step', 'cpu_s'):.2f} |")
print("\n" + line("Python / CLI, wall", rs) + " " + line("Python / CLI, CPU", ratios("python_step", "rodem_run", "cpu_s")))
extra = [1e6 * (v["step_loop"] - v["step_chunk"]) / int(n1) for v in by_repeat("cpu_s").values()]
print(line(f"step(1) x {n1} / step({n1}), wall", ls) + " " +
      line("CPU", ratios("step_loop", "step_chunk", "cpu_s")) +
      f" CPU per call: {', '.join(f'{x:.0f}' for x in extra)} us more; median {statistics.median(extra):.0f} us.")
if any(r["what"] == "baseline_run" for r in rows):
    print("\n" + line("This rodem / BASELINE, wall", ratios("rodem_run", "baseline_run")) + " " +
          line("CPU", ratios("rodem_run", "baseline_run", "cpu_s")) + f" (BASELINE median {med('baseline_run'):.2f} s wall).")
print(f"\nViews: {sys.argv[2]}")
rec = dict(kv.split("=") for kv in sys.argv[3].split())
print(f"\nrecord_contacts on / off, sim.step({rec['steps']}) from the fill, alternating: "
      f"{float(rec['on_over_off']):.3f} (median of 3; {rec['contacts']} contacts listed at the end).")
PY
mv "$out/python.md.tmp" "$out/python.md"
cat "$out/python.md"
