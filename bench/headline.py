#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The performance headline of the README: one table from the benchmarks' CSV files in
results/bench (bench/bench_all.sh runs them all, then this): the rod silo against LIGGGHTS, the
chute against LAMMPS, the hopper bed's cost against its size, and two threads on an idle and a
shared machine. Every ratio is the median of the per-round ratios of alternating runs.

    python3 bench/headline.py [results/bench]   # writes results/bench/headline.md
"""
import csv
import statistics
import sys
from pathlib import Path

out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/bench")


def rows(name):
    path = out / name
    return list(csv.DictReader(path.open())) if path.exists() else []


def ratio_by_round(rs, key_round, slow, fast):
    """Median over rounds of loop(slow) / loop(fast); slow and fast pick a row of a round."""
    by = {}
    for r in rs:
        by.setdefault(r[key_round], []).append(r)
    ratios = []
    for rr in by.values():
        a = [float(r["loop_s"]) for r in rr if slow(r)]
        b = [float(r["loop_s"]) for r in rr if fast(r)]
        if a and b:
            ratios.append(a[0] / b[0])
    return (statistics.median(ratios), len(ratios)) if ratios else (None, 0)


def count(n):
    return f"{n:,}".replace(",", " ")


def fmt(value, unit="x"):
    return "-" if value is None else f"{value:.2f}{unit}"


lines = []


def row(what, value, target_text, note=""):
    lines.append(f"| {what} | {value} | {target_text} | {note} |")


silo = rows("silo.csv")
r1, n1 = ratio_by_round(silo, "repeat", lambda r: r["code"] == "liggghts" and r["threads_or_ranks"] == "1",
                        lambda r: r["code"] == "rodem" and r["threads_or_ranks"] == "1")
row("rod silo discharge: rodem 1 thread vs LIGGGHTS 1 process", fmt(r1), ">= 3x",
    f"{n1} rounds, `bench/bench_silo.sh`")
r2, n2 = ratio_by_round(silo, "repeat", lambda r: r["code"] == "rodem" and r["threads_or_ranks"] == "1",
                        lambda r: r["code"] == "rodem" and r["threads_or_ranks"] == "2")
row("rod silo discharge: rodem 2 threads vs 1", fmt(r2), ">= 1.8x", f"{n2} rounds")

chute = rows("chute.csv")
rc, nc = ratio_by_round(chute, "repeat", lambda r: r["code"] == "lammps",
                        lambda r: r["code"] == "rodem" and r["threads"] == "1")
row("LAMMPS granular chute: rodem 1 thread vs LAMMPS 1 process", fmt(rc), ">= 1.0x",
    f"{nc} rounds, `bench/bench.sh`")

threads = rows("threads.csv")
for machine, target in (("idle", 1.8), ("busy", 1.0)):
    rt, nt = ratio_by_round(threads, "repeat", lambda r, m=machine: r["machine"] == m and r["config"] == "1",
                            lambda r, m=machine: r["machine"] == m and r["config"] == "2")
    where = "on an idle machine" if machine == "idle" else "beside a busy loop"
    row(f"rod silo, 2 threads (team sized at run time) vs 1, {where}", fmt(rt), f">= {target:g}x",
        f"{nt} rounds, `bench/bench_threads.sh`")

hopper = [r for r in rows("hopper.csv") if r["threads"] == "1" and r["model"] == "superposed"]
ns = {int(r["spheres"]): float(r["ns_per_sphere_step"]) for r in hopper}
if ns:
    sizes = sorted(ns)
    small = [s for s in sizes if s <= 150000]
    spread = max(ns[s] for s in small) / min(ns[s] for s in small) if len(small) > 1 else None
    costs = ", ".join(f"{ns[s]:.0f}" for s in sizes)
    row(f"hopper bed, ns per sphere-step at {', '.join(count(s) for s in sizes)} spheres (1 thread)", costs,
        "1e3-1e5 within 25 %", f"max/min {fmt(spread, '')}, `bench/bench_rods.sh hopper`")
    big = [s for s in sizes if s >= 500000]
    mid = min(sizes, key=lambda s: abs(s - 10000))
    if big:
        r6 = ns[big[-1]] / ns[mid]
        row(f"hopper bed, {count(big[-1])} vs {count(mid)} spheres, per sphere-step", fmt(r6), "<= 1.5x")
        b6 = [float(r["bytes_per_sphere"]) for r in hopper if int(r["spheres"]) == big[-1]]
        row(f"hopper bed, memory at {count(big[-1])} spheres", f"{b6[0]:.0f} B per sphere", "<= 1 kB")
else:
    row("hopper bed, ns per sphere-step", "not measured", "1e3-1e5 within 25 %")

head = ("| benchmark | measured | target | how |\n|---|---|---|---|")
text = ("Medians of alternating runs in one invocation per script, on the machine that ran "
        "`bench/bench_all.sh` (docs/performance.md has the full tables and the machine).\n\n"
        + head + "\n" + "\n".join(lines) + "\n")
tmp = out / "headline.md.tmp"
tmp.write_text(text)
tmp.replace(out / "headline.md")
print(text)
