#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Cost at equal error (bench/error_cost/README.md): rodem against Debian's LAMMPS and LIGGGHTS over
# a sweep of the time step, each code's error against a closed form or its own dt -> 0 limit.
# The codes alternate at every step of the sweep, REPEATS times, inside one invocation. Writes
# results/bench/error_cost_*.csv, error_vs_cost.png and error_cost.md, and prints the table.
#
#   bench/bench_error_cost.sh                                # binary, drop, chute: ~15 min on 2 idle cores
#   CASES="binary drop" REPEATS=5 PAIRS=20000 bench/bench_error_cost.sh
#   CASES=chute CHUTE_TIME=0.2 bench/bench_error_cost.sh     # the chute needs RODEM_CHUTE_DIR (bench/README.md)
# Environment: CASES ("binary drop chute"; the chute is skipped with a note when its data is
# missing), REPEATS (3), PAIRS (5000 sphere pairs per binary run), E ("0.3 0.5 0.7 0.9"), RODS
# (900 rods per drop run), SPC (the steps per contact of the binary sweep, "4 5.66 8 ... 1024"),
# DROP_SPC (the drop sweep's, "4 5.66 ... 128"), REF_FACTOR (4: the drop and chute references are 2 and 4 times finer than the sweep's
# finest step), CHUTE_TIME (0.05 LJ time units averaged over), CHUTE_PER_SAMPLE (steps per 0.01:
# "16 32 64 128 256"), BUILD (build-bench), NICE (5), WORK (out/bench_error_cost).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
CASES=${CASES:-binary drop chute}
REPEATS=${REPEATS:-3}
PAIRS=${PAIRS:-5000}
E=${E:-0.3 0.5 0.7 0.9}
RODS=${RODS:-900}
SPC=${SPC:-4 5.66 8 11.3 16 22.6 32 45.3 64 90.5 128 181 256 362 512 724 1024}
DROP_SPC=${DROP_SPC:-4 5.66 8 11.3 16 22.6 32 45.3 64 90.5 128}
REF_FACTOR=${REF_FACTOR:-4}
CHUTE_TIME=${CHUTE_TIME:-0.05}
CHUTE_PER_SAMPLE=${CHUTE_PER_SAMPLE:-16 32 64 128 256}
BUILD=${BUILD:-build-bench}
NICE=${NICE:-5}
WORK=${WORK:-out/bench_error_cost}
PYTHON=${PYTHON:-/usr/bin/python3}   # Debian's, with python3-matplotlib
out=results/bench
mkdir -p "$out" "$WORK"

# 1. Tools (idempotent).
need=()
command -v lmp >/dev/null || need+=(lammps)
command -v liggghts >/dev/null || need+=(liggghts)
"$PYTHON" -c "import matplotlib" 2>/dev/null || need+=(python3-matplotlib)
if ((${#need[@]})); then
  sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_=sudo
  $sudo_ apt-get install -y "${need[@]}"
fi

# 2. Build rodem and bench_chute (Release, at most 2 jobs).
targets=(rodem)
chute_args=()
cases=()
for c in $CASES; do
  if [ "$c" = chute ]; then
    # shellcheck source=chute_common.sh
    . "$root/bench/chute_common.sh"
    if ! chute_source; then echo "bench_error_cost: chute skipped"; continue; fi
    targets+=(bench_chute)
    chute_args=(--chute-dir "$CHUTE_SRC" --bench-chute "$root/$BUILD/bench/bench_chute")
  fi
  cases+=("$c")
done
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
nice -n "$NICE" cmake --build "$BUILD" -j2 --target "${targets[@]}" >/dev/null

# 3. The sweeps (one process: the codes alternate at every step), then the figure and the table.
load=$(uptime | sed 's/.*load average: //')
# shellcheck disable=SC2086
nice -n "$NICE" "$PYTHON" bench/error_cost/error_cost.py "${cases[@]}" --rodem "$root/$BUILD/rodem" \
  --out "$out" --work "$WORK" --repeats "$REPEATS" --pairs "$PAIRS" --e $E --rods "$RODS" --spc $SPC \
  --drop-spc $DROP_SPC \
  --ref-factor "$REF_FACTOR" --chute-time "$CHUTE_TIME" --chute-per-sample $CHUTE_PER_SAMPLE "${chute_args[@]}"
load_end=$(uptime | sed 's/.*load average: //')
"$PYTHON" bench/error_cost/report.py --out "$out" \
  --note "Measured $(date -u +%Y-%m-%d), $(nproc) cores, load average ${load} at the start and ${load_end} at the end (\`REPEATS=$REPEATS PAIRS=$PAIRS RODS=$RODS CASES=\"${cases[*]}\" bench/bench_error_cost.sh\`)."
