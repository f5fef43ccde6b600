#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Medians of bench_micro's Google Benchmark CSV (micro.csv: a few context lines, then the table
with one row per aggregate) as a short markdown table: bench/micro_table.py micro.csv [micro.md]."""
import csv
import io
import sys
from pathlib import Path

from atomic_write import write_atomic

UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def main():
    src = Path(sys.argv[1])
    text = src.read_text()
    start = text.find("name,")
    rows = list(csv.DictReader(io.StringIO(text[start:])))
    med = [r for r in rows if r["name"].endswith("_median")] or [r for r in rows if "_" in r["name"]]
    md = ["| benchmark | real time | CPU time | per body | per sphere | spheres | pairs | active contacts |",
          "|---|---|---|---|---|---|---|---|"]

    def t(x, unit):
        s = float(x) * UNIT[unit]
        return f"{s * 1e9:.1f} ns" if s < 1e-6 else f"{s * 1e6:.1f} us" if s < 1e-3 else f"{s * 1e3:.2f} ms"

    def per(x):
        v = float(x or 0)
        return "" if v <= 0 else f"{v * 1e9:.0f} ns"

    def n(x):
        v = float(x or 0)
        return "" if v <= 0 else f"{v:.0f}"

    for r in med:
        name = r["name"].removesuffix("_median")
        md.append(f"| {name} | {t(r['real_time'], r['time_unit'])} | {t(r['cpu_time'], r['time_unit'])} | "
                  f"{per(r.get('per_body'))} | {per(r.get('per_sphere'))} | {n(r.get('spheres'))} | {n(r.get('pairs'))} | "
                  f"{n(r.get('active_contacts'))} |")
    out = "\n".join(md) + "\n"
    print(out, end="")
    if len(sys.argv) > 2:
        write_atomic(sys.argv[2], out)


if __name__ == "__main__":
    main()
