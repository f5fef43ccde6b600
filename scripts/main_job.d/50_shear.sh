#!/usr/bin/env bash
# Bulk friction in dense shear flow (docs/shear.md): bumpy, superposed (alpha 0.5) and
# spherocylinder rods of 4 d in a Lees-Edwards box at constant pressure, I = 0.1, mu_p = 0.5,
# a short run each (the `short` preset; `./scripts/main_job.sh --full` runs the whole study).
# Writes results/shear_flow.{csv,md,png} and results/shear_runs/. About 1.5 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p results
/usr/bin/python3 verification/shear/shear_study.py --preset short --out results --jobs 2 --threads 1
