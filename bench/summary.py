#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Summarise results/bench/*.csv (written by bench/bench.sh) into README_performance.md."""
import csv
import os
import statistics
import sys
from pathlib import Path

out = Path(sys.argv[1])
repeats, chute_steps = int(sys.argv[2]), int(sys.argv[3])
rows = list(csv.DictReader(open(out / "chute.csv")))


def med(code, th):
    return statistics.median(float(r["sphere_steps_per_s"]) for r in rows if r["code"] == code and int(r["threads"]) == th)


# Ratios per repeat (each repeat ran the codes back to back), then their median.
reps = sorted({int(r["repeat"]) for r in rows})
def rate(rep, code, th):
    return next(float(r["sphere_steps_per_s"]) for r in rows if int(r["repeat"]) == rep and r["code"] == code and int(r["threads"]) == th)
ratio1 = statistics.median(rate(k, "rodem", 1) / rate(k, "lammps", 1) for k in reps)
ratio2 = statistics.median(rate(k, "rodem", 2) / rate(k, "lammps", 1) for k in reps)
speed2 = statistics.median(rate(k, "rodem", 2) / rate(k, "rodem", 1) for k in reps)

ke_r = {int(r["step"]): r for r in csv.DictReader(open(out / "chute_ke_rodem.csv"))}
ke_l = {int(r["step"]): r for r in csv.DictReader(open(out / "chute_ke_lammps.csv"))}
ke_rows = []
for s in sorted(set(ke_r) & set(ke_l)):
    if s == 0:
        continue
    kr, kl = float(ke_r[s]["ke"]), float(ke_l[s]["ke"])
    er, el = float(ke_r[s]["erot"]), float(ke_l[s]["erot"])
    ke_rows.append((s, kr, kl, kr / kl - 1, er, el, er / el - 1))
with open(out / "chute_ke.csv", "w") as f:
    f.write("step,ke_rodem,ke_lammps,ke_rel_diff,erot_rodem,erot_lammps,erot_rel_diff\n")
    for r in ke_rows:
        f.write(",".join(f"{x:.9g}" for x in r) + "\n")

sc = list(csv.DictReader(open(out / "scaling.csv")))
if os.environ.get("OMP_WAIT_POLICY"):
    wait_policy = f"OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}"
elif os.environ.get("GOMP_SPINCOUNT"):
    wait_policy = f"GOMP_SPINCOUNT={os.environ['GOMP_SPINCOUNT']} (spin, then sleep)"
else:
    wait_policy = "libgomp default (spin 300000, then sleep)"
L = []
L.append("## Performance\n")
L.append(f"Measured by `bench/bench.sh` on this machine (2 cores, shared and noisy); medians of {repeats} repeats, "
         "the codes run alternately in one invocation; OpenMP wait policy "
         f"`{wait_policy}`. CSVs in `results/bench/`.\n")
L.append(f"### LAMMPS granular chute benchmark (32 000 spheres, {chute_steps} steps)\n")
L.append("| code | threads/ranks | median sphere-steps/s |")
L.append("|---|---|---|")
L.append(f"| LAMMPS (Debian `lmp`, gran/hooke/history) | 1 | {med('lammps', 1):.3g} |")
L.append(f"| rodem | 1 | {med('rodem', 1):.3g} |")
L.append(f"| rodem | 2 | {med('rodem', 2):.3g} |")
L.append("")
t1 = "met" if ratio1 >= 1.0 else "**missed**"
t2 = "met" if speed2 >= 1.7 else "**missed**"
L.append(f"- rodem / LAMMPS, one thread each: **{ratio1:.3g}x** (target >= 1.0x: {t1}); rodem 2 threads / LAMMPS 1 rank: {ratio2:.3g}x")
L.append(f"- rodem 2 threads / 1 thread: **{speed2:.3g}x** (target >= 1.7x: {t2})")
if ke_rows:
    worst_ke = max(abs(r[3]) for r in ke_rows)
    worst_er = max(abs(r[6]) for r in ke_rows)
    s, kr, kl, dk, er, el, de = ke_rows[-1]
    L.append(f"- physics check (thermo every 100 steps, steps 100-{ke_rows[-1][0]}): translational KE within "
             f"{100 * worst_ke:.2g} %, rotational KE within {100 * worst_er:.2g} % of LAMMPS "
             f"(step {s}: KE {kr:.7g} vs {kl:.7g}, E_rot {er:.5g} vs {el:.5g}); `results/bench/chute_ke.csv`")
L.append("")
L.append("### Rod bed scaling (superposed rods d = 1 mm, N = 11, s = 0.5 mm; Hertz E = 1e7 Pa, dt = 5e-6 s)\n")
L.append("| spheres | rods | threads | sphere-steps/s | rod-steps/s | ns per sphere-step | 2T/1T |")
L.append("|---|---|---|---|---|---|---|")
for r in sc:
    L.append(f"| {r['spheres']} | {r['rods']} | {r['threads']} | {float(r['sphere_steps_per_s']):.3g} | "
             f"{float(r['rod_steps_per_s']):.3g} | {float(r['ns_per_sphere_step']):.1f} | {float(r['speedup_vs_1']):.2f} |")
one = [float(r["ns_per_sphere_step"]) for r in sc if r["threads"] == "1"]
if len(one) >= 2:
    spread = max(one) / min(one) - 1
    L.append("")
    L.append(f"- cost per sphere-step (1 thread) varies by {100 * spread:.0f} % over the sizes "
             f"(target: flat within 25 %: {'met' if spread <= 0.25 else '**missed**'})")
    two = [float(r["speedup_vs_1"]) for r in sc if r["threads"] == "2"]
    if two:
        L.append(f"- 2 threads / 1 thread: {', '.join(f'{x:.2f}x' for x in two)} "
                 f"(target >= 1.7x: {'met' if min(two) >= 1.7 else '**missed**'})")
L.append("")
L.append("The rod silo against LIGGGHTS, the hopper sizes, the models and the micro-benchmarks are in the "
         "blocks below (`bench/bench_silo.sh`, `bench/bench_rods.sh`; all of them: `bench/bench_all.sh`).")
(out / "README_performance.md").write_text("\n".join(L) + "\n")
