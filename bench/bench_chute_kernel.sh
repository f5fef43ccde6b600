#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The chute target (docs/performance.md) probed (bench/chute_kernel.cpp, docs/design.md): rodem's
# solver, a kernel written for single spheres only with rodem's window-averaged contact law (with
# plain sums, and with the solver's exact sums), the same kernel with LAMMPS's midpoint force, and
# Debian's LAMMPS, one thread each, alternating in
# one invocation. Writes results/bench/chute_kernel.csv and chute_kernel.md (medians, ratios to
# LAMMPS, and each code's kinetic energies at the last step as the physics check).
#
#   bench/bench_chute_kernel.sh
#   REPEATS=5 CHUTE_STEPS=2000 BUILD=build bench/bench_chute_kernel.sh
# Environment: REPEATS (3), CHUTE_STEPS (1000), BUILD (build-bench).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
CHUTE_STEPS=${CHUTE_STEPS:-1000}
BUILD=${BUILD:-build-bench}
out=results/bench
mkdir -p "$out"

if ! command -v lmp >/dev/null; then
  sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_=sudo
  $sudo_ apt-get install -y lammps
fi
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
make -C "$BUILD" -j2 bench_chute bench_chute_kernel >/dev/null
bin="$BUILD/bench"

source bench/chute_common.sh
chute_workdir
rows="$tmp/rows.csv"
echo "repeat,code,steps,loop_s,sphere_steps_per_s,ke,erot" > "$rows"
last_ke() {  # the kinetic energies printed at the last step: "ke,erot"
  awk -v s="$CHUTE_STEPS" '$1 == s && NF == 3 {print $2 "," $3}' "$1" | tail -1
}
for rep in $(seq 1 "$REPEATS"); do
  for who in solver kernel_window kernel_exact kernel_midpoint lammps; do
    case $who in
      solver) OMP_NUM_THREADS=1 "$bin/bench_chute" data="$tmp/data.chute" steps="$CHUTE_STEPS" > "$tmp/log" ;;
      kernel_window) "$bin/bench_chute_kernel" data="$tmp/data.chute" steps="$CHUTE_STEPS" window=1 > "$tmp/log" ;;
      kernel_exact) "$bin/bench_chute_kernel" data="$tmp/data.chute" steps="$CHUTE_STEPS" window=1 exact=1 > "$tmp/log" ;;
      kernel_midpoint) "$bin/bench_chute_kernel" data="$tmp/data.chute" steps="$CHUTE_STEPS" window=0 > "$tmp/log" ;;
    esac
    if [ "$who" = lammps ]; then
      lammps_chute
      ke=$(awk -v s="$CHUTE_STEPS" '/^ *Step/{t=1; next} /^Loop time/{t=0} t && NF==5 && $1==s {print $3 "," $4}' "$tmp/lammps.log")
    else
      loop=$(result_field "$tmp/log" loop_s)
      rate=$(result_field "$tmp/log" sphere_steps_per_s)
      ke=$(last_ke "$tmp/log")
    fi
    echo "$rep,$who,$CHUTE_STEPS,$loop,$rate,$ke" >> "$rows"
    echo "chute kernel probe, repeat $rep: $(tail -1 "$rows")"
  done
done

cmd="REPEATS=$REPEATS CHUTE_STEPS=$CHUTE_STEPS bench/bench_chute_kernel.sh"
python3 - "$rows" "$out/chute_kernel.md" "$cmd" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
names = {
    "solver": "rodem's solver (bench_chute)",
    "kernel_window": "single-sphere kernel, rodem's window-averaged law",
    "kernel_exact": "the same with the solver's exact sums (any order, same bits)",
    "kernel_midpoint": "single-sphere kernel, LAMMPS's midpoint force",
    "lammps": "LAMMPS gran/hooke/history (Debian)",
}
by = {k: [r for r in rows if r["code"] == k] for k in names}
# Per repeat, each code's rate over LAMMPS's of the same repeat; the median of those.
lmp = {r["repeat"]: float(r["sphere_steps_per_s"]) for r in by["lammps"]}
lines = ["| code | sphere-steps/s (median) | / LAMMPS (median of the per-repeat ratios) | per repeat | KE, rotational KE at the last step |",
         "|---|---|---|---|---|"]
for k, label in names.items():
    rs = by[k]
    rate = statistics.median(float(r["sphere_steps_per_s"]) for r in rs)
    ratios = [float(r["sphere_steps_per_s"]) / lmp[r["repeat"]] for r in rs]
    lines.append(f"| {label} | {rate:.3g} | {statistics.median(ratios):.2f}x | "
                 f"{', '.join(f'{x:.2f}' for x in ratios)} | {rs[-1]['ke']}, {rs[-1]['erot']} |")
text = (f"Chute, one thread each, {rows[0]['steps']} steps, {len(by['lammps'])} alternating repeats "
        f"(`{sys.argv[3]}`):\n\n" + "\n".join(lines) + "\n")
tmp = sys.argv[2] + ".tmp"
open(tmp, "w").write(text)
import os
os.replace(tmp, sys.argv[2])
print(text)
EOF
cp "$rows" "$out/chute_kernel.csv.tmp" && mv "$out/chute_kernel.csv.tmp" "$out/chute_kernel.csv"
echo "wrote $out/chute_kernel.csv, $out/chute_kernel.md"
