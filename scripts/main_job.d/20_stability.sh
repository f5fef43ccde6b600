#!/usr/bin/env bash
# Issue 5: stability map (dt / t_c from 0.01 to 1; linear and Hertz; impacts, rod, settled pile).
set -euo pipefail
cmake --build build --target rodem_stability -j2 > /dev/null
build/rodem_stability results
/usr/bin/python3 verification/stability/plot.py results
# Conservation: e = 1 rods in a closed box, 1e6 steps; free tumbling rod's angular momentum.
cmake --build build --target rodem_conservation -j2 > /dev/null
build/rodem_conservation results 1000000 | tee results/conservation.txt
