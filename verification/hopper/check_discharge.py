#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks that hopper runs emptied: the rods discharged by the end of each run (discharge.csv of
`rodem run`) over the most rods the hopper held, at least MIN (default 0.9). Prints one line per
run; exits with 1, naming the runs, if any fell short (an arch over the outlet, say).

    python3 verification/hopper/check_discharge.py OUTDIR... [--min 0.9]
"""
import argparse
import csv
import os
import sys


def discharged_fraction(outdir):
    with open(os.path.join(outdir, "discharge.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    held = max((int(float(r["in_hopper_count"])) for r in rows), default=0)
    out = int(float(rows[-1]["discharged_count"])) if rows else 0
    return out, held, (out / held if held else 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdirs", nargs="+")
    ap.add_argument("--min", type=float, default=0.9, help="least discharged fraction")
    a = ap.parse_args()
    short = []
    for d in a.outdirs:
        out, held, frac = discharged_fraction(d)
        ok = frac >= a.min
        print(f"{d}: {out} of {held} rods discharged ({frac * 100:.1f} %)"
              + ("" if ok else f": BELOW {a.min * 100:.0f} %, the hopper did not empty"))
        if not ok:
            short.append(d)
    if short:
        print(f"check_discharge: {', '.join(short)} did not empty", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
