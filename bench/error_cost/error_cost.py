#!/usr/bin/env python3
"""Cost at equal error: rodem against LAMMPS and LIGGGHTS over a sweep of the time step
(bench/error_cost/README.md). Writes OUT/error_cost_CASE.csv, one row per case, code and step;
report.py turns them into the figure and the table."""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import binary  # noqa: E402
import chute  # noqa: E402
import drop  # noqa: E402
from common import CSV_HEADER, write_atomic  # noqa: E402

CASES = {"binary": binary, "drop": drop, "chute": chute}


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("cases", nargs="*", default=["binary", "drop"], help=f"of {', '.join(CASES)}")
    p.add_argument("--rodem", default="build/rodem")
    p.add_argument("--lmp", default="lmp")
    p.add_argument("--liggghts", default="liggghts")
    p.add_argument("--out", default="results/bench")
    p.add_argument("--work", default="out/bench_error_cost")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seed", type=int, default=2024)
    p.add_argument("--pairs", type=int, default=5000, help="binary: sphere pairs per run")
    p.add_argument("--e", type=float, nargs="+", default=[0.3, 0.5, 0.7, 0.9], help="binary: restitutions")
    p.add_argument("--spc", type=float, nargs="+",
                   default=[4, 5.66, 8, 11.3, 16, 22.6, 32, 45.3, 64, 90.5, 128, 181, 256, 362, 512, 724, 1024],
                   help="binary: steps per contact (rodem's automatic dt; LAMMPS gets the same dt)")
    p.add_argument("--drop-spc", type=float, nargs="+", default=[4, 5.66, 8, 11.3, 16, 22.6, 32, 45.3, 64, 90.5, 128],
                   help="drop: steps per end-on contact (every code gets the same dt)")
    p.add_argument("--rods", type=int, default=900, help="drop: rods per run (spread over the angles)")
    p.add_argument("--betas", type=float, nargs="+", default=[0, 10, 20, 30, 40, 50, 60, 70, 80],
                   help="drop: impact angles [deg]")
    p.add_argument("--ref-factor", type=float, default=4.0,
                   help="drop, chute: the reference steps are this many times finer than the finest of the sweep")
    p.add_argument("--chute-dir", default="", help="chute: folder with LAMMPS's in.chute and data.chute")
    p.add_argument("--bench-chute", default="build/bench/bench_chute")
    p.add_argument("--chute-time", type=float, default=0.05, help="chute: simulated time (LJ units) averaged over")
    p.add_argument("--chute-sample", type=float, default=0.01, help="chute: time between kinetic-energy samples")
    p.add_argument("--chute-per-sample", type=int, nargs="+", default=[16, 32, 64, 128, 256],
                   help="chute: steps per sample interval (dt = chute_sample / this; 100 is the chute's 1e-4)")
    a = p.parse_args()
    unknown = [c for c in a.cases if c not in CASES]
    if unknown:
        print(f"error_cost: unknown case {unknown[0]!r} (of {', '.join(CASES)})", file=sys.stderr)
        return 2
    # The codes run inside their work folders: every path absolute.
    for k in ("rodem", "lmp", "liggghts", "bench_chute"):
        if "/" in getattr(a, k):
            setattr(a, k, str(Path(getattr(a, k)).resolve()))
    work = Path(a.work).resolve()
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.time()

    def log(msg):
        print(f"[{time.time() - t0:6.0f} s] {msg}", flush=True)

    for case in a.cases:
        rows = []
        log(f"case {case}")
        CASES[case].run(a, work, rows, log)
        write_atomic(Path(a.out) / f"error_cost_{case}.csv", CSV_HEADER + "\n" + "\n".join(rows) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
