#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The rod silo's discharge (bench/bench_silo.sh's 3000 rods of 11 spheres, 2000 steps from the
# cached fill) distributed: 1 process x 1 thread, 2 processes x 1 thread and 1 process x 2
# threads (hybrid: ranks x threads), alternating, REPEATS rounds; the stepping's seconds
# (summary.json's wall_seconds), medians and ratios, whether every layout ends with the same
# final_state.csv, and where two processes' time goes by phase. Writes results/bench/mpi/silo.md.
#   bench/bench_mpi_silo.sh                  # RODEM=build/rodem (built with -DRODEM_MPI=ON) REPEATS=3
# One process runs without the launcher (the serial run). The fill (about 6 min on one thread)
# is poured once and reused (bench/silo_common.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
RODEM=${RODEM:-build/rodem}
MPIEXEC=${MPIEXEC:-mpiexec}
REPEATS=${REPEATS:-3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$RODEM" --version | grep -q MPI || { echo "bench_mpi_silo: $RODEM is not built with MPI (cmake -DRODEM_MPI=ON)" >&2; exit 2; }
source bench/silo_common.sh
silo_fill "$RODEM"
out=results/bench/mpi
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sets=("${SILO_SETS[@]}" --set simulation.duration=0.13)  # 2000 timed steps
: > "$tmp/times"
for r in $(seq "$REPEATS"); do
  for layout in 1x1 2x1 1x2; do
    IFS=x read -r np th <<< "$layout"
    d="$tmp/$layout"; rm -rf "$d"
    # --allow-unstable: as bench/bench_silo.sh (LIGGGHTS's dt, just above rodem's Hertz limit).
    # One process is the plain serial run (no launcher), the baseline.
    launch=("$MPIEXEC" --oversubscribe -np "$np")
    [ "$np" = 1 ] && launch=()
    GOMP_SPINCOUNT=30000 "${launch[@]}" "$RODEM" run bench/silo/silo.toml --out "$d" --quiet \
      --threads "$th" --fixed-threads --restart "$SILO_CKPT" --allow-unstable "${sets[@]}"
    s=$(python3 -c "import json; j = json.load(open('$d/summary.json')); print(j['wall_seconds'], j['neighbor_builds'])")
    # Where each process's time went (summary.json's processes[].seconds).
    python3 -c "import json; print(json.dumps([p['seconds'] for p in json.load(open('$d/summary.json')).get('processes', [])]))" \
      >> "$tmp/phases_$layout"

    echo "$layout $s $(md5sum < "$d/final_state.csv" | cut -c1-12)" >> "$tmp/times"
    echo "round $r: $np process(es) x $th thread(s): $s s" >&2
  done
done
python3 - "$tmp/times" "$REPEATS" "$out/silo.md" "$tmp/phases_2x1" <<'PY'
import json, statistics, sys
src, repeats, dest, phases = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
t, md5, builds = {}, set(), {}
for line in open(src):
    layout, s, n, h = line.split()
    t.setdefault(layout, []).append(float(s))
    builds[layout] = int(n)
    md5.add(h)
base = statistics.median(t["1x1"])
rows = [f"Rod silo discharge (3000 rods of 11 spheres, 2000 steps from the settled fill), medians of {repeats} "
        "alternating rounds:", "",
        "| processes x threads | stepping [s] | speed-up | neighbour builds (summary.json) |", "|---|---|---|---|"]
for layout in ("1x1", "2x1", "1x2"):
    m = statistics.median(t[layout])
    rows.append(f"| {layout.replace('x', ' x ')} | {m:.2f} | {base / m:.2f} | {builds[layout]} |")
rows += ["", "Every run's final_state.csv: " + ("the same bytes." if len(md5) == 1 else f"{len(md5)} different ones.")]
runs = [json.loads(line) for line in open(phases)]
if runs and runs[0]:
    rows += ["", "Two processes: each one's seconds by phase of the step (summary.json's processes[].seconds), "
             "medians of the rounds:", "", "| phase | " + " | ".join(f"process {k}" for k in range(len(runs[0]))) + " |",
             "|---|" + "---|" * len(runs[0])]
    for name in runs[0][0]:
        rows.append(f"| {name} | " + " | ".join(f"{statistics.median(r[k][name] for r in runs):.3f}"
                                               for k in range(len(runs[0]))) + " |")
open(dest, "w").write("\n".join(rows) + "\n")
print("\n".join(rows))
PY
