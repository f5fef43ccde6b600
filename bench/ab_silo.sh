#!/usr/bin/env bash
# A/B timing of rodem binaries on the rod silo's discharge (docs/performance.md): each
# binary restarts the cached fill of bench/bench_silo.sh (run that once first) and runs its
# 2000 timed steps; the binaries alternate, REPEATS rounds; prints the loop seconds per binary
# (summary.json's wall_seconds), the discharge's neighbour rebuilds and the md5 of each final
# state (equal hashes: same trajectory).
#   bench/ab_silo.sh OLD/rodem NEW/rodem            # THREADS=1 REPEATS=3 by default
#   THREADS=2 REPEATS=5 bench/ab_silo.sh A/rodem B/rodem
#   bench/ab_silo.sh build/rodem::simulation.skin_growth=1 build/rodem::simulation.skin_growth=16
# An argument BIN::KEY=VALUE[::KEY=VALUE...] runs BIN with those extra --set overrides.
# Waiting threads spin at most SPINCOUNT (30000, as bench/bench_silo.sh with YIELD=1), then sleep.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
THREADS=${THREADS:-1}
REPEATS=${REPEATS:-3}
SPINCOUNT=${SPINCOUNT:-30000}
source bench/silo_common.sh
ckpt=$(ls results/bench/silo_fill/*-r3000-f24000-e0.5/rodem/checkpoints/t_0000.120000.ckpt 2>/dev/null | head -1 || true)
[ -n "$ckpt" ] || { echo "ab_silo: no cached fill; run bench/bench_silo.sh or bench/bench_threads.sh first" >&2; exit 2; }
sets=("${SILO_SETS[@]}" --set simulation.duration=0.13)  # 2000 timed steps
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$REPEATS"); do
  for arg in "$@"; do
    IFS=: read -r -a parts <<< "${arg//::/:}"
    b=${parts[0]}
    extra=()
    for kv in "${parts[@]:1}"; do extra+=(--set "$kv"); done
    d="$tmp/run"; rm -rf "$d"
    # --allow-unstable: LIGGGHTS's dt (5e-6 s) is 0.084 of the stiffest compound contact's
    # duration, just above rodem's Hertz limit of 0.08 (docs/model.md, Compound contacts).
    env -u OMP_WAIT_POLICY GOMP_SPINCOUNT="$SPINCOUNT" "$b" run bench/silo/silo.toml --out "$d" --quiet --threads "$THREADS" --fixed-threads --restart "$ckpt" --allow-unstable "${sets[@]}" "${extra[@]}"
    read -r s builds < <(python3 -c "import json; j = json.load(open('$d/summary.json')); print(j['wall_seconds'], j['neighbor_builds'])")  # (a restart counts its own builds)
    echo "round $r $arg loop_s=$s neighbor_builds=$builds final_state_md5=$(md5sum < "$d/final_state.csv" | cut -c1-12)"
  done
done
