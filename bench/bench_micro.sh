#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One section of bench/bench_rods.sh (see there and bench/README.md for the environment knobs).
exec "$(dirname "$0")/bench_rods.sh" micro
