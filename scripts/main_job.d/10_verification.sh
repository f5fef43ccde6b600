#!/usr/bin/env bash
# Drop-and-bounce sweep, the paper's Figs. 6-7, convergence in dt / k_n / alpha, damping
# mass, run time vs error, flat and near-flat landings -> results/ (verification/README.md and
# verification/flat_landing.md explain each).
set -euo pipefail
verification/run_all.sh build results
