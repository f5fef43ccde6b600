#!/usr/bin/env python3
"""A scaling model of distributed runs (docs/parallel.md), built from what bench/bench_mpi.sh
measured (results/bench/mpi/mpi.md): the cost of a sphere-step on one process, and, for the bed
of 1e6 spheres on 8 processes, the ghosts each holds and the messages and bytes it sends per
step. A model, not a measurement: it assumes cubic subdomains, ghosts in a shell of fixed width
(so their number goes as the subdomain's surface, n^(2/3)), and a stated network.

    bench/mpi_model.py [results/bench/mpi/mpi.md]

Per step and process, for n spheres per process:
    compute   c n                   c: seconds per sphere-step (each pair is computed once)
    share     d n / 10              d: what two processes on one machine spent per owned body and
                                    step beyond half the serial time (the rebuilds' full share
                                    of every body, the refresh and the forces' return, the
                                    reductions), measured; it does not shrink with more processes
    refresh   m alpha + b / beta    m messages, b bytes per step, the ghosts' motion out and their
                                    forces back (measured, scaled as n^(2/3))
    reduce    k 2 alpha log2 P      k small reductions per step (the step's maxima, the guards)
    counts    P alpha_a / R         the sparse exchange's count exchange (MPI_Alltoall) at each
                                    share of the bodies, every R steps (measured); the ghosts'
                                    refresh goes between known neighbours, without one; 0 with
                                    a neighbour-only share too
Efficiency: c n over the step's time."""
import math
import re
import sys

ALPHA = 2e-6        # s: point-to-point latency (InfiniBand HDR class)
BETA = 12.5e9       # B/s: bandwidth (100 Gb/s)
ALPHA_A = 0.5e-6    # s per process: an MPI_Alltoall of one number each, per process
REDUCTIONS = 2      # per step: the step's maxima with whether to rebuild (one), the guard flag
SPHERES_PER_ROD = 20

src = sys.argv[1] if len(sys.argv) > 1 else "results/bench/mpi/mpi.md"
text = open(src).read()
m = re.search(r"Bed of (\d+) rods of 10 spheres, (\d+) steps.*?\| 1 \| ([\d.]+) \|.*?\| 2 \| ([\d.]+) \|", text, re.S)
rods, steps, t1, t2 = int(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4))
c = t1 / (rods * 10 * steps)
d = max(0.0, (t2 - 0.5 * t1) / (steps * 0.5 * rods))
rows = re.findall(r"\| 8 \| (\d+)-(\d+) \| (\d+)-(\d+) \| ([\d.]+) \| ([\d.]+), ([\d.]+) \| ([\d.]+) \|", text)
if not rows:
    sys.exit("mpi_model: no 8-process row in " + src)
own_lo, own_hi, gh_lo, gh_hi, msg, kb, _, shares = rows[0]
per_share = float(shares)  # shares of the bodies per step
owned8 = 0.5 * (int(own_lo) + int(own_hi))
g8 = 0.5 * (int(gh_lo) + int(gh_hi)) / owned8
n8 = owned8 * SPHERES_PER_ROD
m8, b8 = float(msg), float(kb) * 1e3


def step_time(n, P, neighbour_only):
    shell = (n / n8) ** (2.0 / 3.0)     # ghosts, messages' bytes: the subdomain's surface
    compute = c * n + (d * n / 10.0 if P > 1 else 0.0)
    msgs = min(26.0, m8 * max(1.0, math.log2(P) / 3.0)) if P > 1 else 0.0  # up to 26 neighbours in 3D
    refresh = msgs * ALPHA + b8 * shell / BETA if P > 1 else 0.0
    reduce = REDUCTIONS * 2.0 * ALPHA * math.log2(P) if P > 1 else 0.0
    counts = 0.0 if neighbour_only or P == 1 else P * ALPHA_A * per_share
    return compute + refresh + reduce + counts


def efficiency(n, P, neighbour_only):
    return c * n / step_time(n, P, neighbour_only)


out = [f"Measured: c = {c * 1e9:.1f} ns per sphere-step (one process); d = {d * 1e9:.1f} ns per owned rod "
       f"and step (two processes); at 8 processes of the 1e6-sphere bed, "
       f"{g8:.3f} ghosts per owned body, {m8:.2f} messages and {b8 / 1e3:.1f} kB per step, "
       + (f"a share every {1.0 / per_share:.0f} steps." if per_share > 0 else "no share in the steps measured."),
       f"Network: latency {ALPHA * 1e6:g} us, bandwidth {BETA / 1e9:g} GB/s, Alltoall {ALPHA_A * 1e6:g} us per process.",
       "", "Weak scaling, 1e8 / 1024 spheres per process (efficiency against one process of the same size):", "",
       "| processes | spheres | efficiency now | with a neighbour-only share too |", "|---|---|---|---|"]
n_weak = 1e8 / 1024
for P in (8, 64, 256, 1024):
    out.append(f"| {P} | {n_weak * P:.3g} | {efficiency(n_weak, P, False):.0%} | {efficiency(n_weak, P, True):.0%} |")
out += ["", "Strong scaling (speed-up over one process):", "",
        "| processes | 1e6 spheres now | 1e6, neighbour-only share | 1e8 spheres now | 1e8, neighbour-only share |", "|---|---|---|---|---|"]
for P in (2, 8, 64, 256, 1024):
    cells = []
    for N in (1e6, 1e8):
        for nb in (False, True):
            cells.append(f"{c * N / step_time(N / P, P, nb):.3g}")
    out.append(f"| {P} | " + " | ".join(cells) + " |")
print("\n".join(out))
