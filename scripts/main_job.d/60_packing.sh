#!/usr/bin/env bash
# Random jammed packings of frictionless rods (docs/verification.md, "Jammed packings"): spheres,
# and at L/D = 0.45 spherocylinders and superposed rods of alpha 0.55 (dimers) and 0.775, 3
# packings each of 100-180 bodies, compressed by the isotropic pressure control down to
# p d / k_n = 1e-4 (the `quick` preset, about 1.5 min on 2 cores; `./scripts/main_job.sh --full`
# runs the whole study). Writes results/packing.{csv,md,png} and results/packing_runs/.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p results
/usr/bin/python3 verification/packing/packing_study.py --preset quick --out results --jobs 2
if [ "${RODEM_FULL:-0}" = 1 ]; then
  # Every model (spherocylinders L/D = 0 ... 2, superposed alpha 0.25 ... 0.9 and bumpy rods at
  # L/D = 0.45, 1 and 2, dimers), 5 packings of at least 400 bodies, down to p d / k_n = 1e-5.
  /usr/bin/python3 verification/packing/packing_study.py --preset full --out results/packing_full --jobs 2 \
    --shear-csv results/shear_models/shear_flow.csv
fi
