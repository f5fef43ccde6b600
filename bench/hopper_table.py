#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""bench_hopper's size table (hopper.csv, one row per model, size and thread count) as a result
markdown block, with the targets of docs/performance.md: cost per sphere-step flat within 25 % over the sizes
(1 thread) from 1e3 to 1e5 spheres, 1e6 within 1.5x of 1e4 and at most 1 kB per sphere, 2 threads >= 1.7x
one. bench/hopper_table.py hopper.csv [hopper.md] [command]."""
import csv
import sys

from atomic_write import write_atomic

TARGET_SPREAD = 0.25
TARGET_SPEEDUP = 1.7
TARGET_MILLION = 1.5  # ns per sphere-step at 1e6 over that at 1e4
TARGET_BYTES = 1000.0  # per sphere at 1e6


def main():
    rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["rods"] and int(r["threads"]) >= 1]
    command = sys.argv[3] if len(sys.argv) > 3 else "bench/bench_rods.sh hopper"
    md = []
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = [r for r in rows if r["model"] == model]
        md.append(f"`{command}`: the packed hopper of `data/hopper_3d.toml` ({model} rods, "
                  f"alpha {float(mine[0]['alpha']):.2f}, N = {mine[0]['spheres_per_rod']}, outlet "
                  f"{'open' if mine[0]['open'] == '1' else 'closed'}), dt = {float(mine[0]['dt_s']):.4g} s; "
                  f"medians of {mine[0]['repeats']} timed blocks per size and thread count, sizes and thread counts alternating in one process.\n")
        md.append("| spheres | rods | threads | steps per block | sphere-steps/s | rod-steps/s | ns per sphere-step | "
                  "2T/1T | active contacts | listed pairs / sphere | builds / 1000 steps | bytes / sphere |")
        md.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in mine:
            md.append(f"| {r['spheres']} | {r['rods']} | {r['threads']} | {r['steps']} | "
                      f"{float(r['sphere_steps_per_s']):.3g} | {float(r['rod_steps_per_s']):.3g} | "
                      f"{float(r['ns_per_sphere_step']):.1f} | {float(r['speedup_vs_1']):.2f} | {r['active_contacts']} | "
                      f"{float(r['listed_pairs_per_sphere']):.2f} | {float(r['neighbor_builds_per_1000_steps']):.2f} | {r.get('bytes_per_sphere') or '-'} |")
        ns1 = {int(r["spheres"]): float(r["ns_per_sphere_step"]) for r in mine if r["threads"] == "1"}
        one = [v for n, v in ns1.items() if n <= 150000]
        spread = max(one) / min(one) - 1 if one else float("nan")
        verdict = "met" if spread <= TARGET_SPREAD else "**missed**"
        md.append("")
        md.append(f"- cost per sphere-step (1 thread) from {min(one):.1f} to {max(one):.1f} ns over the sizes up to 1e5: "
                  f"spread {spread * 100:.0f} % (target: flat within {TARGET_SPREAD * 100:.0f} %: {verdict})")
        big = [n for n in ns1 if n > 500000]
        mid = [n for n in ns1 if 5000 <= n <= 20000]
        if big and mid:
            ratio = ns1[big[0]] / ns1[mid[0]]
            bytes_big = next(float(r["bytes_per_sphere"]) for r in mine if int(r["spheres"]) == big[0] and r.get("bytes_per_sphere"))
            md.append(f"- {big[0]} spheres: {ratio:.2f}x the cost per sphere-step of {mid[0]} (target <= {TARGET_MILLION}x: "
                      f"{'met' if ratio <= TARGET_MILLION else '**missed**'}), {bytes_big:.0f} bytes per sphere "
                      f"(target <= {TARGET_BYTES:.0f}: {'met' if bytes_big <= TARGET_BYTES else '**missed**'})")
        two = [(r["spheres"], float(r["speedup_vs_1"])) for r in mine if r["threads"] == "2"]
        if two:
            parts = ", ".join(f"{s:.2f}x ({n} spheres)" for n, s in two)
            md.append(f"- 2 threads / 1 thread: {parts} (target >= {TARGET_SPEEDUP}x)")
        md.append("")
    out = "\n".join(md).rstrip() + "\n"
    print(out, end="")
    if len(sys.argv) > 2:
        write_atomic(sys.argv[2], out)


if __name__ == "__main__":
    main()
