#!/usr/bin/env bash
# Sets up, builds and regenerates everything in results/: the paper's figures and error tables,
# the friction and stability studies, and the hopper pictures. `--full` adds the long studies.
# Each part is a script in scripts/main_job.d/, run in name order.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
mkdir -p results
export RODEM_FULL=0
[ "${1:-}" = "--full" ] && export RODEM_FULL=1
start=$(date +%s)
for step in scripts/main_job.d/*.sh; do
  [ -e "$step" ] || continue
  echo "== $step"
  t0=$(date +%s)
  bash "$step"
  echo "   ($(( $(date +%s) - t0 )) s)"
done
/usr/bin/python3 scripts/update_readme.py
echo "main job done in $(( $(date +%s) - start )) s; results in $(pwd)/results"
