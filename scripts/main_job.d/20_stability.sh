#!/usr/bin/env bash
# Issue 5: stability map (dt / t_c from 0.01 to 1; linear and Hertz; impacts, rod, settled pile).
set -euo pipefail
cmake --build build --target rodem_stability -j2 > /dev/null
build/rodem_stability results
/usr/bin/python3 verification/stability/plot.py results
