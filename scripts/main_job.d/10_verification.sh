#!/usr/bin/env bash
# Issue 3: drop-and-bounce sweep, the paper's Figs. 6-7, convergence in dt / k_n / alpha, damping
# mass, run time vs error -> results/ (verification/README.md explains each).
set -euo pipefail
verification/run_all.sh build results
