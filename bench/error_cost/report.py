#!/usr/bin/env python3
"""Figure and table of the cost-at-equal-error benchmark from its CSVs (error_cost.py):
OUT/error_vs_cost.png (error against wall time, one panel per case, every code in each) and
OUT/error_cost.md (the wall time and the steps per contact each code needs for 1 % and 0.1 %,
and each peer's time over rodem's)."""
import argparse
import csv
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from atomic_write import write_atomic  # noqa: E402

TOLS = (0.01, 0.001)
STYLE = {"rodem": ("C0", "o"), "lammps": ("C3", "s"), "liggghts": ("C2", "^")}
TITLE = {"binary": "(b) binary sphere impacts", "drop": "(a) drop-and-bounce", "chute": "(c) chute <ke>",
         "silo": "(d) silo discharge"}


def load(out):
    rows = []
    for p in sorted(Path(out).glob("error_cost_*.csv")):
        if p.name.endswith("_limits.csv"):
            continue
        with open(p) as f:
            rows += list(csv.DictReader(f))
    for r in rows:
        for k in ("steps_per_contact", "dt", "error_rms", "loop_s"):
            r[k] = float(r[k])
    return rows


def reach(points, tol, key):
    """The `key` (wall time or steps per contact) where the error falls to tol and stays there:
    log-log interpolation between the last point above tol and the first below, the points in
    order of cost. None where no point of the sweep is below tol."""
    pts = sorted(points, key=lambda r: r["steps_per_contact"])
    idx = None
    for i in range(len(pts) - 1, -1, -1):
        if pts[i]["error_rms"] > tol:
            break
        idx = i
    if idx is None:
        return None, "not reached"
    if idx == 0:
        return pts[0][key], "coarsest step already below"
    a, b = pts[idx - 1], pts[idx]
    if b["error_rms"] <= 0 or a["error_rms"] <= 0:
        return b[key], ""
    f = (math.log(tol) - math.log(a["error_rms"])) / (math.log(b["error_rms"]) - math.log(a["error_rms"]))
    return math.exp(math.log(a[key]) + f * (math.log(b[key]) - math.log(a[key]))), ""


def groups(rows):
    out = {}
    for r in rows:
        out.setdefault((r["case"], r["variant"]), {}).setdefault(r["code"], []).append(r)
    order = ["drop", "binary", "chute", "silo"]
    return dict(sorted(out.items(), key=lambda kv: (order.index(kv[0][0]) if kv[0][0] in order else 9, kv[0][1])))


def figure(gs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(gs)
    cols = min(3, n)
    nrow = math.ceil(n / cols)
    fig, axes = plt.subplots(nrow, cols, figsize=(4.6 * cols, 3.6 * nrow), squeeze=False)
    for ax, ((case, variant), codes) in zip(axes.flat, gs.items()):
        for code, pts in codes.items():
            pts = sorted(pts, key=lambda r: r["steps_per_contact"])
            c, m = STYLE.get(code, ("k", "x"))
            ax.loglog([r["loop_s"] for r in pts], [max(r["error_rms"], 1e-9) for r in pts], marker=m, color=c,
                      label=code, ms=4)
        for tol in TOLS:
            ax.axhline(tol, color="0.6", lw=0.7, ls=":")
        ax.set_title(f"{TITLE.get(case, case)}, {variant}", fontsize=9)
        ax.set_xlabel("wall time of the run loop [s]", fontsize=8)
        ax.set_ylabel("rms relative error", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    tmp = Path(path).with_name(Path(path).stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)


def table(gs):
    lines = ["| case | code | bodies | t at 1 % [s] | t at 0.1 % [s] | vs rodem at 1 % | vs rodem at 0.1 % | "
             "steps/contact at 1 % | at 0.1 % | error at the coarsest step | reference |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (case, variant), codes in gs.items():
        rt = {tol: reach(codes.get("rodem", []), tol, "loop_s")[0] for tol in TOLS}
        for code, pts in codes.items():
            cells = []
            for key in ("loop_s",):
                for tol in TOLS:
                    v, note = reach(pts, tol, key)
                    cells.append(f"{v:.3g}" + (f" ({note})" if note else "") if v is not None else note)
            for tol in TOLS:
                v = reach(pts, tol, "loop_s")[0]
                if code == "rodem":
                    cells.append("1")
                elif v is not None and rt[tol] is not None:
                    cells.append(f"**{v / rt[tol]:.2g}x**")
                elif rt[tol] is not None:
                    cells.append("peer never reaches it")
                else:
                    cells.append("rodem never reaches it")
            for tol in TOLS:
                v, _ = reach(pts, tol, "steps_per_contact")
                cells.append(f"{v:.3g}" if v is not None else "-")
            coarse = min(pts, key=lambda r: r["steps_per_contact"])
            cells.append(f"{100 * coarse['error_rms']:.3g} % at {coarse['steps_per_contact']:.3g}")
            lines.append(f"| {TITLE.get(case, case)}, {variant} | {code} | {pts[0]['bodies']} | " + " | ".join(cells)
                         + f" | {pts[0]['reference']} |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--out", default="results/bench")
    p.add_argument("--note", default="", help="a line put above the table (load, command)")
    a = p.parse_args()
    rows = load(a.out)
    if not rows:
        print(f"report: no error_cost_*.csv in {a.out}", file=sys.stderr)
        return 1
    gs = groups(rows)
    figure(gs, Path(a.out) / "error_vs_cost.png")
    md = ["### Cost at equal error (`results/bench/error_cost.md`)", ""]
    if a.note:
        md += [a.note, ""]
    md += [table(gs), "",
           "Wall time: the run loop (rodem `summary.json` `wall_seconds` / `bench_chute` loop; LAMMPS's and "
           "LIGGGHTS's `Loop time`), median of the repeats, set-up excluded. \"vs rodem\": the peer's time over "
           "rodem's at the same error (> 1: rodem is faster). Steps per contact: per the case's contact time "
           "(bench/error_cost/README.md). A time is interpolated (log-log) between the last sweep point above the "
           "tolerance and the first below it, the error staying below at every finer step."]
    write_atomic(Path(a.out) / "error_cost.md", "\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
