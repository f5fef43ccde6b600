#!/usr/bin/env bash
# Hopper discharge (SPEC §5, issue 6): the 2D and 3D hoppers at their default size, with the
# paper's Fig. 8 snapshots, the flow-rate plot and the ParaView series, into results/hopper_2d and
# results/hopper_3d. About 1 min (2D) + 3-4 min (3D) on 2 cores. The Beverloo study is
# scripts/beverloo.sh (not run here).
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
