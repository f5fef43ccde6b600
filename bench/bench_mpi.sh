#!/usr/bin/env bash
# Distributed runs (docs/parallel.md) on this machine: a bed of rods settling in a box
# (bench/mpi_bed.py) on 1 and 2 processes of one thread, alternating, REPEATS rounds (the
# stepping's seconds, summary.json's wall_seconds; median and ratio); then what a process sends
# per step, messages and bytes (summary.json's "processes"), for a bed of 1e6 spheres on 2, 4 and
# 8 processes (more processes than cores: --oversubscribe; the volume is real, the time is not),
# and the memory each process held at its peak (summary.json's peak_memory_bytes), beside the
# same bed on one process. Writes results/bench/mpi/mpi.md.
#   bench/bench_mpi.sh                      # RODEM=build/rodem REPEATS=3 STEPS=1000
#   TIME_RODS=4000 TRAFFIC_RODS=5000 bench/bench_mpi.sh   # a quick look
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
RODEM=${RODEM:-build/rodem}
MPIEXEC=${MPIEXEC:-mpiexec}
REPEATS=${REPEATS:-3}
STEPS=${STEPS:-1000}
TIME_RODS=${TIME_RODS:-20000}        # 2e5 spheres, rods of 10
TRAFFIC_RODS=${TRAFFIC_RODS:-50000}  # 1e6 spheres, rods of 20
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$RODEM" --version | grep -q MPI || { echo "bench_mpi: $RODEM is not built with MPI (cmake -DRODEM_MPI=ON)" >&2; exit 2; }
out=results/bench/mpi
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
duration=$(python3 -c "print($STEPS * 2e-6)")
python3 bench/mpi_bed.py "$TIME_RODS" 10 "$tmp/time.toml"
python3 bench/mpi_bed.py "$TRAFFIC_RODS" 20 "$tmp/traffic.toml"
run() {  # run NP SCENE DIR
  "$MPIEXEC" --oversubscribe -np "$1" "$RODEM" run "$2" --out "$3" --quiet --threads 1 --fixed-threads \
    --overwrite --set simulation.duration="$duration"
}
: > "$tmp/times"
for r in $(seq "$REPEATS"); do
  for np in 1 2; do
    run "$np" "$tmp/time.toml" "$tmp/t$np"
    echo "$np $(python3 -c "import json; print(json.load(open('$tmp/t$np/summary.json'))['wall_seconds'])")" >> "$tmp/times"
    echo "round $r: $np process(es): $(tail -1 "$tmp/times" | cut -d' ' -f2) s" >&2
  done
done
for np in 1 2 4 8; do
  run "$np" "$tmp/traffic.toml" "$tmp/m$np"
  cp "$tmp/m$np/summary.json" "$tmp/traffic_$np.json"
done
python3 - "$tmp" "$TIME_RODS" "$TRAFFIC_RODS" "$STEPS" "$out/mpi.md" <<'PY'
import json, statistics, sys
tmp, time_rods, traffic_rods, steps, dest = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
t = {1: [], 2: []}
for line in open(f"{tmp}/times"):
    np_, s = line.split()
    t[int(np_)].append(float(s))
m1, m2 = statistics.median(t[1]), statistics.median(t[2])
rows = [f"Bed of {time_rods} rods of 10 spheres, {steps} steps, one thread per process, medians of "
        f"{len(t[1])} alternating rounds:", "", "| processes | stepping [s] | speed-up |", "|---|---|---|",
        f"| 1 | {m1:.3f} | 1 |", f"| 2 | {m2:.3f} | {m1 / m2:.2f} |", "",
        f"Bed of {traffic_rods} rods of 20 spheres ({20 * traffic_rods:.3g} spheres), {steps} steps: what each process "
        "sends per step (point-to-point), and what it holds at the end:", "",
        "| processes | bodies owned (min-max) | ghosts (min-max) | messages per step (mean) | kB per step (mean, max) | rebuilds per step |",
        "|---|---|---|---|---|---|"]
for np_ in (2, 4, 8):
    p = json.load(open(f"{tmp}/traffic_{np_}.json"))["processes"]
    own = [q["owned"] for q in p]
    gh = [q["ghosts"] for q in p]
    msg = [q["messages_per_step"] for q in p]
    kb = [q["bytes_per_step"] / 1e3 for q in p]
    rows.append(f"| {np_} | {min(own)}-{max(own)} | {min(gh)}-{max(gh)} | {statistics.mean(msg):.2f} | "
                f"{statistics.mean(kb):.1f}, {max(kb):.1f} | {p[0]['shares_per_step']:.3f} |")
mb = lambda b: b / 1e6
serial = json.load(open(f"{tmp}/traffic_1.json"))
rows += ["", f"The same bed: the memory each process held at its peak (summary.json's peak_memory_bytes; "
         "process 0 builds the scene and gathers every body for the outputs, the others hold their share "
         "from the start):", "",
         "| processes | process 0 [MB] | each other process, max [MB] | bodies held at once, max of the others | "
         "other / serial memory |", "|---|---|---|---|---|",
         f"| 1 | {mb(serial['peak_memory_bytes']):.0f} | - | - | - |"]
for np_ in (2, 4, 8):
    p = json.load(open(f"{tmp}/traffic_{np_}.json"))["processes"]
    other = max(q["peak_memory_bytes"] for q in p[1:])
    rows.append(f"| {np_} | {mb(p[0]['peak_memory_bytes']):.0f} | {mb(other):.0f} | "
                f"{max(q['held_max'] for q in p[1:])} of {traffic_rods} | {other / serial['peak_memory_bytes']:.2f} |")
open(dest, "w").write("\n".join(rows) + "\n")
print("\n".join(rows))
PY
