#!/usr/bin/env bash
# Beverloo study (issue 6 item 6; not part of the default main job): steady discharge rate of a
# flat-bottomed silo vs outlet width, 2D (6 widths, 3 packings, bumpy rods at 3 widths) and 3D
# (4 widths), fitted with GSL; design and limits in verification/hopper/BEVERLOO.md. Writes
# results/beverloo/report.md (+ 2d/, 3d/: table.csv, fit.txt, beverloo.png, steadiness.png).
# Runs 2 single-threaded rodem processes at once; ~2 h of CPU in all (~1.1 h wall on 2 free
# cores; 3.5 h of process time on a shared machine). Finished runs are reused (--fresh reruns);
# `--dims 2` for 2D only, `--analyse-only` to redo the tables and plots. BUILD=dir picks the build.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
nice -n 5 cmake --build "$BUILD" --target rodem rodem_beverloo_fit -j 2 >/dev/null
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
"$PY" verification/hopper/beverloo.py --rodem "$BUILD/rodem" --fit "$BUILD/rodem_beverloo_fit" --out results/beverloo "$@"
