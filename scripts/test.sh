#!/usr/bin/env bash
# Sets up, builds and runs the default test suite (unit tests and quick verification). The tests
# labelled `long` (the fuzzers, each installed header compiled on its own) are left out: run them
# with `cd build && ctest -L long` (.ci/run does).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cd build && ctest --output-on-failure -j "$(nproc)" -LE long "$@"
