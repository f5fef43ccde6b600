#!/usr/bin/env bash
# Sets up, builds and regenerates everything in results/: the paper's figures and error tables,
# the friction and stability studies, and the hopper pictures. `--full` adds the long studies.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
mkdir -p results
FULL=0
[ "${1:-}" = "--full" ] && FULL=1
export RODEM_FULL=$FULL
for step in verification/run_all.sh verification/friction/run.sh verification/stability/run.sh data/hopper/run.sh; do
  if [ -x "$step" ]; then echo "== $step"; "./$step"; fi
done
echo "results in $(pwd)/results"
