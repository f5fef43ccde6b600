#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The instruction set chosen at configure time (CMake's RODEM_SIMD, RODEM_FMA;
# docs/performance.md#instruction-sets): the generic build against wider ones, alternating in one
# invocation, one thread each: the rod silo's discharge (bench/bench_silo.sh's 3000 rods, 2000
# steps from the cached fill), the LAMMPS chute (bench_chute, 1000 steps) and the sheared box of
# spheres against the hopper bed (bench_shear, 4096 spheres). Also whether each build gives the
# generic build's bits: the 3D hopper's final_state.csv (0.3 s) and the verification tables
# (rodem_verify errors dt stiffness overlap flat_landing, its run times left out), and whether
# the verification tests (ctest -L verify) pass in each build. Writes results/bench/simd.md.
#   bench/bench_simd.sh                            # LEVELS="x86-64-v3 x86-64-v3+fma" REPEATS=3
#   LEVELS="x86-64-v3 x86-64-v4 native" bench/bench_simd.sh
# A level "L+fma" builds -march=L with RODEM_FMA=ON. Builds go to build-simd-<level>/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
LEVELS=${LEVELS:-"x86-64-v3 x86-64-v3+fma"}
out=results/bench
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source bench/silo_common.sh
source bench/chute_common.sh
chute_source

builds=(generic $LEVELS)
for level in "${builds[@]}"; do
  simd=${level%+fma}; fma=OFF; [ "$simd" != "$level" ] && fma=ON
  dir=build-simd-$level
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DRODEM_SIMD="$simd" -DRODEM_FMA=$fma -DRODEM_BUILD_TESTS=ON \
    -DRODEM_BUILD_PYTHON=OFF >/dev/null
  cmake --build "$dir" -j2 --target rodem rodem_verify bench_chute bench_shear rodem_verify_tests \
    rodem_flat_landing_tests rodem_conservation >/dev/null
  # The verification targets in this build (ctest -L verify): met or not.
  (cd "$dir" && ctest -L verify >/dev/null 2>&1) && echo "$level met" >> "$tmp/verify" || echo "$level missed" >> "$tmp/verify"
done
silo_fill build-simd-generic/rodem

# Bits: against the generic build.
for level in "${builds[@]}"; do
  dir=build-simd-$level
  "$dir/rodem" run data/hopper_3d.toml --out "$tmp/hopper_$level" --quiet --threads 1 --fixed-threads \
    --set simulation.duration=0.3
  "$dir/rodem_verify" --out "$tmp/verify_$level" errors dt stiffness overlap flat_landing >/dev/null
  # (flat_landing.csv's last column is a run time)
  sed -i 's/,[^,]*$//' "$tmp/verify_$level/flat_landing.csv"
done
: > "$tmp/times"
for r in $(seq "$REPEATS"); do
  for level in "${builds[@]}"; do
    dir=build-simd-$level
    GOMP_SPINCOUNT=30000 "$dir/rodem" run bench/silo/silo.toml --out "$tmp/silo" --overwrite --quiet --threads 1 \
      --fixed-threads --restart "$SILO_CKPT" --allow-unstable "${SILO_SETS[@]}" --set simulation.duration=0.13
    s=$(python3 -c "import json; print(json.load(open('$tmp/silo/summary.json'))['wall_seconds'])")
    echo "silo $level $s $(md5sum < "$tmp/silo/final_state.csv" | cut -c1-12)" >> "$tmp/times"
    c=$(OMP_NUM_THREADS=1 "$dir/bench/bench_chute" data="$CHUTE_SRC/data.chute" steps=1000 | sed -n 's/.*loop_s=\([^ ]*\).*/\1/p')
    echo "chute $level $c -" >> "$tmp/times"
    sh=$(OMP_NUM_THREADS=1 "$dir/bench/bench_shear" spheres=4096 repeats=1 threads=1 csv="$tmp/shear.csv" |
         sed -n 's/.*case=shear threads=1 ns_per_sphere_step=\([^ ]*\).*/\1/p')
    echo "shear $level $sh -" >> "$tmp/times"
    echo "round $r: $level: silo $s s, chute $c s, shear $sh ns" >&2
  done
done
python3 - "$tmp" "$out/simd.md" "$REPEATS" "${builds[@]}" <<'PY'
import filecmp, os, statistics, sys
tmp, dest, repeats, builds = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
t, silo_md5 = {}, {}
for line in open(os.path.join(tmp, "times")):
    case, level, s, h = line.split()
    t.setdefault((case, level), []).append(float(s))
    if case == "silo": silo_md5.setdefault(level, set()).add(h)
def same_tree(a, b):
    names = sorted(os.listdir(a))
    return names == sorted(os.listdir(b)) and all(filecmp.cmp(os.path.join(a, n), os.path.join(b, n), shallow=False) for n in names)
def tables_differ(a, b):
    return [n for n in sorted(os.listdir(a)) if not filecmp.cmp(os.path.join(a, n), os.path.join(b, n), shallow=False)]
def cells(path):  # every number of a table, in order
    out = []
    for line in open(path):
        for c in line.replace("|", ",").split(","):
            try: out.append(float(c))
            except ValueError: pass
    return out
def largest_difference(a, b, names):
    # The largest relative difference of a table cell, and the largest absolute one of the cells
    # below 1e-9 in magnitude (residuals at round-off, such as a flat landing's spin, in SI units).
    rel, small, where = 0.0, 0.0, ""
    for n in names:
        x, y = cells(os.path.join(a, n)), cells(os.path.join(b, n))
        if len(x) != len(y): return float("inf"), 0.0, n
        for u, v in zip(x, y):
            if u == v or (u != u and v != v): continue
            if max(abs(u), abs(v)) < 1e-9:
                small = max(small, abs(u - v))
            elif abs(u - v) / max(abs(u), abs(v)) > rel:
                rel, where = abs(u - v) / max(abs(u), abs(v)), n
    return rel, small, where
verify = dict(line.split() for line in open(os.path.join(tmp, "verify")))
rows = []
for level in builds:
    med = {c: statistics.median(t[(c, level)]) for c in ("silo", "chute", "shear")}
    base = {c: statistics.median(t[(c, "generic")]) for c in ("silo", "chute", "shear")}
    hop = filecmp.cmp(os.path.join(tmp, f"hopper_{level}", "final_state.csv"),
                      os.path.join(tmp, "hopper_generic", "final_state.csv"), shallow=False)
    diff = tables_differ(os.path.join(tmp, f"verify_{level}"), os.path.join(tmp, "verify_generic"))
    silo_same = silo_md5[level] == silo_md5["generic"]
    rel, small, where = largest_difference(os.path.join(tmp, f"verify_{level}"), os.path.join(tmp, "verify_generic"), diff)
    bits = "same" if hop and not diff and silo_same else "differ: " + ", ".join(
        ([] if hop else ["hopper"]) + ([] if silo_same else ["silo"]) +
        ([f"{len(diff)} of {len(os.listdir(os.path.join(tmp, 'verify_generic')))} tables, by at most {rel:.2g} "
          f"relative ({where}), residuals below 1e-9 by at most {small:.2g}"] if diff else []))
    rows.append(f"| {level} | {med['silo']:.3f} ({base['silo'] / med['silo']:.3f}x) | {med['chute']:.3f} ({base['chute'] / med['chute']:.3f}x) "
                f"| {med['shear']:.1f} ({base['shear'] / med['shear']:.3f}x) | {bits} | {verify[level]} |")
text = (f"`bench/bench_simd.sh`, one thread, {repeats} alternating rounds, medians (speed-up over the generic build):\n\n"
        "| build | silo discharge [s] | chute, 1000 steps [s] | sheared box [ns per sphere-step] | bits against the generic build "
        "| verification targets (`ctest -L verify`) |\n"
        "|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        "Bits: the 3D hopper's final_state.csv (0.3 s), the silo's final_state.csv, and the verification tables "
        "(rodem_verify errors dt stiffness overlap flat_landing, run times left out).\n")
open(dest + ".tmp", "w").write(text)
os.replace(dest + ".tmp", dest)
print(text)
PY
