#!/usr/bin/env bash
# A/B of rodem binaries on the two default hoppers (data/hopper_2d.toml, data/hopper_3d.toml):
# each binary runs each hopper in turn, REPEATS rounds, one thread; prints per run the wall time,
# the time step and steps, and the flow-rate fit of verification/hopper/plot_hopper.py.
#   bench/ab_hopper.sh OLD/rodem NEW/rodem            # REPEATS=1 by default
#   DIMS=3 SETS="--set source.0.seed=7" bench/ab_hopper.sh OLD/rodem NEW/rodem   # another pour
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-1}
DIMS=${DIMS:-2 3}
read -r -a sets <<< "${SETS:-}"
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$REPEATS"); do
  for dim in $DIMS; do
    for b in "$@"; do
      out="$tmp/run"; rm -rf "$out"
      "$b" run "data/hopper_${dim}d.toml" --out "$out" --quiet --threads 1 "${sets[@]}"
      "$PY" verification/hopper/plot_hopper.py "$out" > /dev/null 2>&1 || true
      "$PY" - "$out" "$b" "$dim" "$r" <<'PY'
import json, sys
out, b, dim, r = sys.argv[1:]
s = json.load(open(f"{out}/summary.json"))
fr = dict(l.split(None, 1) for l in open(f"{out}/flow_rate.txt") if l.strip())
print(f"round {r} {dim}D {b} wall_s={s['wall_seconds']:.1f} dt={s['time_step']:.4g} steps={s['steps']} "
      f"flow_g_per_s={float(fr['steady_flow_rate_kg_per_s'].split()[0]) * 1e3:.3g} "
      f"discharged={float(fr['discharged_fraction']) * 100:.1f}%")
PY
    done
  done
done
