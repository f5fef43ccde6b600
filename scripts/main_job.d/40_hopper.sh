#!/usr/bin/env bash
# Hopper discharge (the paper's Sec. 4): the 2D and 3D hoppers at their default size, with the
# paper's Fig. 8 snapshots, the flow-rate plot and the ParaView series, into results/hopper_2d and
# results/hopper_3d. About 1 min (2D) + 3-4 min (3D) on 2 cores. Both must empty (checked at the
# end). The Beverloo study is scripts/beverloo.sh (not run here).
set -euo pipefail
cd "$(dirname "$0")/../.."
RODEM=${RODEM:-build/rodem}
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
for dim in 2 3; do
  out=results/hopper_${dim}d
  rm -rf "$out"
  /usr/bin/time -f "   hopper_${dim}d: %e s wall" "$RODEM" run data/hopper_${dim}d.toml --out "$out"
  "$PY" verification/hopper/plot_hopper.py "$out"
  sed 's/^/   /' "$out/flow_rate.txt"
done
# Headline for README.md and docs/verification.md.
"$PY" - <<'PY'
import json, os
rows = ["| hopper | rods poured | discharged in the 1 s window | steady flow rate | wall time |", "|---|---|---|---|---|"]
for dim in (2, 3):
    d = f"results/hopper_{dim}d"
    if not os.path.exists(f"{d}/summary.json"):
        continue
    s = json.load(open(f"{d}/summary.json"))
    fr = dict(l.split(None, 1) for l in open(f"{d}/flow_rate.txt") if l.strip())
    rate = float(fr["steady_flow_rate_kg_per_s"].split()[0])
    rows.append(f"| {dim}D (`data/hopper_{dim}d.toml`) | {s.get('inserted', '?')} | "
                f"{float(fr['discharged_fraction']) * 100:.1f} % | {rate * 1e3:.3g} g/s | {s['wall_seconds']:.0f} s |")
open("results/hopper_headline.md", "w").write("\n".join(rows) + "\n\nPictures: `results/hopper_2d/snapshots.png`, "
                                              "`results/hopper_3d/snapshots.png`; flow: `flow_rate.png`.\n")
PY
# Both hoppers must empty (at least 90 % of their rods out by T = 2 s, docs/verification.md): a
# hopper that arches is a regression, and the main job stops here, naming it.
"$PY" verification/hopper/check_discharge.py results/hopper_2d results/hopper_3d --min 0.9 | sed 's/^/   /'
