#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Helpers of bench/bench_silo.sh (the rod-silo side-by-side with LIGGGHTS, bench/silo/README.md).

  silo_report.py loop LIGGGHTS_LOG                 -> "<loop seconds> <steps> <atoms>" of the last run
  silo_report.py rodem-stats FINAL_STATE N S       -> sphere statistics of a rodem state (one CSV row)
  silo_report.py liggghts-stats LOG first|last     -> the same from LIGGGHTS's thermo rows of the last run
  silo_report.py summary SILO_CSV PHYSICS_CSV OUT_MD [CPU_CSV]  -> medians, ratios, tables (printed, and OUT_MD)

Sphere statistics, the same quantities for both codes: spheres in the system, spheres whose centre
is below the bottom (z < 0: in or under the outlet), mean and largest sphere height [mm], root mean
square sphere speed [m/s] (sphere centre velocities v + w x r).
"""
import csv
import math
import os
import re
import statistics
import sys

STATS_HEADER = "spheres,spheres_below_bottom,mean_z_mm,max_z_mm,rms_speed"


def last_run_lines(path):
    """Lines of the last run of a LIGGGHTS log: from its last thermo header to its Loop time line."""
    lines = open(path, errors="replace").read().splitlines()
    loops = [i for i, l in enumerate(lines) if l.startswith("Loop time of")]
    if not loops:
        sys.exit(f"{path}: no 'Loop time of' line (LIGGGHTS failed?)")
    end = loops[-1]
    heads = [i for i in range(end) if re.match(r"^\s*Step\s", lines[i])]
    return lines[heads[-1] : end + 1]


def cmd_loop(path):
    line = last_run_lines(path)[-1]
    m = re.match(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", line)
    if not m:
        sys.exit(f"{path}: cannot read '{line}'")
    print(m.group(1), m.group(3), m.group(4))


def fmt_stats(n, below, mean_z, max_z, rms):
    return f"{n},{below},{mean_z * 1e3:.4f},{max_z * 1e3:.4f},{rms:.5g}"


def cmd_rodem_stats(path, n_spheres, spacing):
    n_spheres, spacing = int(n_spheres), float(spacing)
    n = below = 0
    sz = 0.0
    zmax = -math.inf
    v2 = 0.0
    with open(path) as f:
        for r in csv.DictReader(f):
            x = [float(r[k]) for k in ("x", "y", "z")]
            v = [float(r[k]) for k in ("vx", "vy", "vz")]
            w = [float(r[k]) for k in ("wx", "wy", "wz")]
            a = [float(r[k]) for k in ("ax", "ay", "az")]
            for k in range(n_spheres):
                o = (k - 0.5 * (n_spheres - 1)) * spacing
                rr = [o * c for c in a]
                z = x[2] + rr[2]
                vs = [v[0] + w[1] * rr[2] - w[2] * rr[1], v[1] + w[2] * rr[0] - w[0] * rr[2],
                      v[2] + w[0] * rr[1] - w[1] * rr[0]]
                n += 1
                below += z < 0.0
                sz += z
                zmax = max(zmax, z)
                v2 += vs[0] ** 2 + vs[1] ** 2 + vs[2] ** 2
    print(fmt_stats(n, below, sz / max(n, 1), zmax, math.sqrt(v2 / max(n, 1))))


def cmd_liggghts_stats(path, which):
    rows = []
    for l in last_run_lines(path)[1:-1]:
        p = l.split()
        if len(p) == 7 and p[0].isdigit():
            rows.append(p)
    if not rows:
        sys.exit(f"{path}: no thermo rows")
    step, atoms, below, zmean, zmax, msq, _ = rows[0] if which == "first" else rows[-1]
    print(fmt_stats(int(atoms), int(float(below)), float(zmean), float(zmax), math.sqrt(float(msq))))


def median(v):
    return statistics.median(v) if v else float("nan")


def cmd_summary(silo_csv, physics_csv, out_md, cpu_csv=""):
    rows = list(csv.DictReader(open(silo_csv)))
    rate = {}
    for r in rows:
        key = (r["code"], int(r["threads_or_ranks"]))
        rate.setdefault(key, {})[int(r["repeat"])] = float(r["sphere_steps_per_s"])
    first = rows[0]
    out = [f"Rod silo, {first['rods']} rods ({first['spheres']} spheres), {first['steps']} timed steps of "
           f"discharge from the settled fill, {len({r['repeat'] for r in rows})} repeats "
           f"(alternating LIGGGHTS 1 rank, rodem 1 thread, rodem 2 threads, LIGGGHTS 2 ranks); "
           f"waiting threads/ranks: {os.environ.get('SILO_WAITS', 'default')}.", "",
           "| code | threads / ranks | median loop [s] | median sphere-steps/s | runs |", "|---|---|---|---|---|"]
    for key in sorted(rate, key=lambda k: (k[0] != "liggghts", k[1])):
        loops = [float(r["loop_s"]) for r in rows if (r["code"], int(r["threads_or_ranks"])) == key]
        out.append(f"| {key[0]} | {key[1]} | {median(loops):.3f} | {median(list(rate[key].values())):.4g} | {len(loops)} |")

    def ratio(a, b):
        if a not in rate or b not in rate:
            return None
        per = [rate[a][k] / rate[b][k] for k in rate[a] if k in rate[b]]
        return median(per), median(list(rate[a].values())) / median(list(rate[b].values())), per

    out += ["", "| ratio | median of per-repeat ratios | ratio of medians | per repeat | target |", "|---|---|---|---|---|"]
    for name, a, b, target in (("rodem 1 thread / LIGGGHTS 1 rank", ("rodem", 1), ("liggghts", 1), ">= 3"),
                               ("rodem 2 threads / rodem 1 thread", ("rodem", 2), ("rodem", 1), ">= 1.7"),
                               ("rodem 2 threads / LIGGGHTS 2 ranks", ("rodem", 2), ("liggghts", 2), ""),
                               ("LIGGGHTS 2 ranks / LIGGGHTS 1 rank", ("liggghts", 2), ("liggghts", 1), "")):
        r = ratio(a, b)
        if r:
            out.append(f"| {name} | {r[0]:.3f} | {r[1]:.3f} | {' '.join(f'{x:.3f}' for x in r[2])} | {target} |")
    if cpu_csv and os.path.exists(cpu_csv):
        crow = list(csv.DictReader(open(cpu_csv)))
        if crow:
            out += ["", "Whole processes (set-up included), medians: CPU seconds / wall seconds. Well under the "
                    "thread or rank count means the run waited for a core another process held (shared machine).", "",
                    "| code | threads / ranks | median wall [s] | median CPU [s] | CPU / wall |", "|---|---|---|---|---|"]
            for key in sorted({(r["code"], int(r["threads_or_ranks"])) for r in crow}, key=lambda k: (k[0] != "liggghts", k[1])):
                sel = [r for r in crow if (r["code"], int(r["threads_or_ranks"])) == key]
                w = median([float(r["process_wall_s"]) for r in sel])
                c = median([float(r["process_cpu_s"]) for r in sel])
                out.append(f"| {key[0]} | {key[1]} | {w:.2f} | {c:.2f} | {c / w:.2f} |")
    if os.path.exists(physics_csv):
        prow = list(csv.DictReader(open(physics_csv)))
        out += ["", "Same work? Sphere statistics of the two codes at the start (end of the fill) and the end "
                "of the timed discharge (statistically alike, not equal: each code pours its own random rods):", "",
                "| code | when | step | spheres | spheres below the bottom | mean z [mm] | top z [mm] | rms sphere speed [m/s] |",
                "|---|---|---|---|---|---|---|---|"]
        for r in prow:
            out.append(f"| {r['code']} | {r['when']} | {r['step']} | {r['spheres']} | {r['spheres_below_bottom']} | "
                       f"{r['mean_z_mm']} | {r['max_z_mm']} | {r['rms_speed']} |")
    text = "\n".join(out) + "\n"
    tmp = out_md + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, out_md)
    print(text, end="")


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    cmd, args = sys.argv[1], sys.argv[2:]
    {"loop": cmd_loop, "rodem-stats": cmd_rodem_stats, "liggghts-stats": cmd_liggghts_stats,
     "summary": cmd_summary}[cmd](*args)


if __name__ == "__main__":
    main()
