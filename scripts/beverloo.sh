#!/usr/bin/env bash
# Beverloo study (issue 6; not part of the default main job): steady hopper discharge rate vs
# outlet width, 5 widths in 2D and 4 in 3D plus a bumpy-rod run each, fitted with GSL. Writes
# results/beverloo/report.md. About 5 min (2D) + 15-20 min (3D) on 2 cores; `--dims 2` for 2D only.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
nice -n 5 cmake --build "$BUILD" --target rodem rodem_beverloo_fit -j 2 >/dev/null
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
"$PY" verification/hopper/beverloo.py --rodem "$BUILD/rodem" --fit "$BUILD/rodem_beverloo_fit" --out results/beverloo "$@"
