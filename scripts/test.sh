#!/usr/bin/env bash
# Sets up, builds and runs the default test suite (unit tests and quick verification).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cd build && ctest --output-on-failure -j "$(nproc)" "$@"
