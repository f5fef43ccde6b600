#!/usr/bin/env bash
# Long studies, only with `./scripts/main_job.sh --full`: the Beverloo scaling study (2D and 3D,
# about 2 h of CPU, see verification/hopper/BEVERLOO.md) and the whole shear-flow study (six rod
# models, I = 1e-3 ... 0.1, mu_p = 0.5 and 0.1, 500 rods: days of CPU at I = 1e-3, docs/shear.md). The benchmarks against LAMMPS stay separate (bench/bench.sh).
set -euo pipefail
if [ "${RODEM_FULL:-0}" = 1 ]; then
  ./scripts/beverloo.sh
  mkdir -p results/shear_full
  # The single-rod errors at the study's second particle friction, mu_p = 0.1.
  OMP_NUM_THREADS=1 ./build/friction_study --dim 3 --mu 0.1 --skip-stiffness --out results/friction_mu0.1 --jobs 2
  /usr/bin/python3 verification/shear/shear_study.py --preset full --out results/shear_full --jobs 2 --threads 1 \
    --friction-csv results/friction_bumpiness.csv results/friction_mu0.1/friction_bumpiness.csv
  # The rotating drum's dynamic angle of repose, three rod models over Fr = 0.003 ... 0.1 (hours).
  /usr/bin/python3 verification/drum/drum_study.py --build build --out results/drum --full
else
  echo "   (skipped: ./scripts/main_job.sh --full runs the Beverloo study, the drum study and the whole shear-flow study)"
fi
