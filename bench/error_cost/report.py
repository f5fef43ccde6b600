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
TITLE = {"binary": "(b) binary sphere impacts", "drop": "(a) drop-and-bounce", "chute": "(c) chute",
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


def reach(points, tol):
    """Steps per contact where the error falls to tol and stays there: log-log interpolation
    between the last point above tol and the first below, the points in order of steps. None
    where no point of the sweep is below tol."""
    pts = sorted(points, key=lambda r: r["steps_per_contact"])
    idx = None
    for i in range(len(pts) - 1, -1, -1):
        if pts[i]["error_rms"] > tol:
            break
        idx = i
    if idx is None:
        return None, "not reached"
    if idx == 0:
        return pts[0]["steps_per_contact"], "coarsest step already below"
    a, b = pts[idx - 1], pts[idx]
    if b["error_rms"] <= 0:
        return b["steps_per_contact"], ""
    f = (math.log(tol) - math.log(a["error_rms"])) / (math.log(b["error_rms"]) - math.log(a["error_rms"]))
    la, lb = math.log(a["steps_per_contact"]), math.log(b["steps_per_contact"])
    return math.exp(la + f * (lb - la)), ""


def cost_model(points):
    """Loop seconds = c0 + c1 steps, fitted to the sweep by least squares of the relative
    residuals (each point weighs the same, short runs as much as long ones; c0 clamped at >= 0:
    the set-up a loop carries, such as rodem's first neighbour build in bench_chute), and steps per
    unit of steps per contact. The error is deterministic, the times noisy: a time at a tolerance
    comes from this fit at the steps the tolerance needs, not from the two noisy points beside it."""
    xs = [float(r["steps"]) for r in points]
    ys = [r["loop_s"] for r in points]
    w = [1.0 / (y * y) for y in ys]
    sw, sx, sy = sum(w), sum(a * x for a, x in zip(w, xs)), sum(a * y for a, y in zip(w, ys))
    sxx, sxy = sum(a * x * x for a, x in zip(w, xs)), sum(a * x * y for a, x, y in zip(w, xs, ys))
    det = sw * sxx - sx * sx
    c1 = (sw * sxy - sx * sy) / det if det > 0 else sy / sx
    c0 = (sy - c1 * sx) / sw if det > 0 else 0.0
    if c0 < 0 or c1 <= 0:
        c0, c1 = 0.0, sxy / sxx
    per_spc = sum(float(r["steps"]) / r["steps_per_contact"] for r in points) / len(points)
    return c0, c1, per_spc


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
            err = [max(r["error_rms"], 1e-9) for r in pts]
            # Markers: the measured loop times; line: the least-squares cost line at each step.
            c0, c1, _ = cost_model(pts)
            ax.loglog([r["loop_s"] for r in pts], err, ls="none", marker=m, color=c, ms=3.5, alpha=0.45)
            ax.loglog([c0 + c1 * float(r["steps"]) for r in pts], err, marker=m, color=c, ms=3.5, label=code)
        for tol in TOLS:
            ax.axhline(tol, color="0.6", lw=0.7, ls=":")
        ax.set_title(f"{TITLE.get(case, case)}, {variant}", fontsize=9)
        ax.set_xlabel("wall time of the run loop [s] (faint: measured; line: fitted)", fontsize=8)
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
    lines = ["| case | code | bodies | steps/contact at 1 % | at 0.1 % | loop ms per step | t at 1 % [s] | "
             "t at 0.1 % [s] | peer / rodem at 1 % | at 0.1 % | error at the coarsest step |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    refs = []
    for (case, variant), codes in gs.items():
        t_at = {}
        for code, pts in codes.items():
            c0, c1, per_spc = cost_model(pts)
            for tol in TOLS:
                spc, note = reach(pts, tol)
                t_at[code, tol] = (spc, note, None if spc is None else c0 + c1 * spc * per_spc)
        for code, pts in codes.items():
            c0, c1, _ = cost_model(pts)
            cells = []
            for tol in TOLS:
                spc, note, _ = t_at[code, tol]
                cells.append(f"{spc:.3g}" + (" (coarsest)" if note.startswith("coarsest") else "") if spc else note)
            cells.append(f"{1e3 * c1:.3g}")
            for tol in TOLS:
                t = t_at[code, tol][2]
                cells.append(f"{t:.3g}" if t is not None else "-")
            for tol in TOLS:
                t, tr = t_at[code, tol][2], t_at.get(("rodem", tol), (None, "", None))[2]
                if code == "rodem":
                    cells.append("1")
                elif t is not None and tr is not None:
                    cells.append(f"**{t / tr:.2g}x**")
                else:
                    cells.append("-")
            coarse = min(pts, key=lambda r: r["steps_per_contact"])
            cells.append(f"{100 * coarse['error_rms']:.3g} % at {coarse['steps_per_contact']:.3g}")
            lines.append(f"| {TITLE.get(case, case)}, {variant} | {code} | {pts[0]['bodies']} | " + " | ".join(cells) + " |")
            refs.append(f"{case}/{code}: {pts[0]['reference']}")
    return "\n".join(lines), sorted(set(refs))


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
    tab, refs = table(gs)
    md += [tab, "", "References: " + "; ".join(refs) + ".", "",
           "Wall time: the run loop (rodem `summary.json` `wall_seconds` / `bench_chute` loop; LAMMPS's and "
           "LIGGGHTS's `Loop time`), median of the repeats, set-up excluded. Steps per contact: per the case's "
           "contact time (bench/error_cost/README.md), interpolated (log-log) between the last sweep point above "
           "the tolerance and the first below it, the error staying below at every finer step. Loop ms per step: "
           "the slope of a line through the loop times against the steps (least squares of the relative "
           "residuals); the time at a tolerance "
           "is that line at the steps the tolerance needs. \"peer / rodem\": the peer's time over rodem's at the "
           "same error (> 1: rodem is faster); it is the ratio of the steps needed times the ratio of the cost "
           "per step."]
    write_atomic(Path(a.out) / "error_cost.md", "\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
