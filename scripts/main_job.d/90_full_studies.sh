#!/usr/bin/env bash
# Long studies, only with `./scripts/main_job.sh --full`: the Beverloo scaling study (2D and 3D,
# about 2 h of CPU, see verification/hopper/BEVERLOO.md). The benchmarks against LAMMPS stay separate (scripts/bench.sh).
set -euo pipefail
if [ "${RODEM_FULL:-0}" = 1 ]; then
  ./scripts/beverloo.sh
else
  echo "   (skipped: ./scripts/main_job.sh --full runs the Beverloo study)"
fi
