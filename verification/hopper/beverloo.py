#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Beverloo study (SPEC §5, issue 6): steady discharge rate W against outlet width D for the 2D
and 3D hoppers (data/hopper_{2,3}d.toml, outlet moved with --set, wall angle kept), fitted by
W = C (D - k d)^n with GSL (rodem_beverloo_fit); steadiness (the rate in the first and second
halves of the fit window); bumpy vs superposed rods of the same length and diameter.
Writes OUTDIR/{2d,3d}/table.csv, fit.txt, beverloo.png and OUTDIR/report.md.

    python3 verification/hopper/beverloo.py --rodem build/rodem --fit build/rodem_beverloo_fit \
        --out results/beverloo [--dims 2 3]
"""
import argparse
import csv
import os
import subprocess
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Outlet widths [m]; the funnel keeps its angle (the wall's top end moves with the outlet).
WIDTHS = {2: [0.020, 0.025, 0.030, 0.037, 0.045], 3: [0.013, 0.016, 0.019, 0.023]}
D_SPHERE = {2: 1.0e-3, 3: 1.5e-3}
N_EXPECTED = {2: 1.5, 3: 2.5}


def overrides_2d(D):
    a, top = D / 2, D / 2 + 0.030
    s = [f"wall.0.vertices=[[{-a}, 0.0], [{-top}, 0.040]]", f"wall.1.vertices=[[{a}, 0.0], [{top}, 0.040]]",
         f"wall.2.vertices=[[{-top}, 0.040], [{-top}, 0.100]]", f"wall.3.vertices=[[{top}, 0.040], [{top}, 0.100]]",
         f"wall.4.vertices=[[{-a - 0.002}, -0.0005], [{a + 0.002}, -0.0005]]",
         f"source.0.region_min=[{-top + 0.006}, 0.065]", f"source.0.region_max=[{top - 0.006}, 0.095]"]
    return s


def overrides_3d(D):
    a, b, h, H = D / 2, D / 2 + 0.010, 0.015, 0.060
    def poly(vs):
        return "[" + ", ".join("[%r, %r, %r]" % v for v in vs) + "]"
    faces = []
    for sx in (-1, 1):
        faces.append([(sx * a, -a, 0.0), (sx * a, a, 0.0), (sx * b, b, h), (sx * b, -b, h)])
    for sy in (-1, 1):
        faces.append([(-a, sy * a, 0.0), (a, sy * a, 0.0), (b, sy * b, h), (-b, sy * b, h)])
    for sx in (-1, 1):
        faces.append([(sx * b, -b, h), (sx * b, b, h), (sx * b, b, H), (sx * b, -b, H)])
    for sy in (-1, 1):
        faces.append([(-b, sy * b, h), (b, sy * b, h), (b, sy * b, H), (-b, sy * b, H)])
    c, z = a + 0.002, -0.00075
    faces.append([(-c, -c, z), (c, -c, z), (c, c, z), (-c, c, z)])
    s = [f"wall.{i}.vertices={poly(f)}" for i, f in enumerate(faces)]
    s += [f"source.0.region_min=[{-b + 0.004}, {-b + 0.004}, 0.030]", f"source.0.region_max=[{b - 0.004}, {b - 0.004}, 0.055]"]
    return s


def read_discharge(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in r.items()} for r in rows]


def slope(pts):
    n = len(pts)
    mt = sum(p[0] for p in pts) / n
    mm = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mt) ** 2 for p in pts)
    return sum((p[0] - mt) * (p[1] - mm) for p in pts) / sxx if sxx > 0 else 0.0


def steady(rows, lo=0.15, hi=0.70):
    """Rate [kg/s] fitted while the discharged count goes from lo to hi of the rods the hopper
    held when it opened, and the rates of the window's two halves (steadiness)."""
    n0 = max(r["in_hopper_count"] for r in rows)
    pts = [(r["t"], r["discharged_mass"]) for r in rows if lo * n0 <= r["discharged_count"] <= hi * n0]
    if len(pts) < 4:
        return 0.0, 0.0, 0.0, n0, rows[-1]["discharged_count"]
    half = len(pts) // 2
    return slope(pts), slope(pts[: half + 1]), slope(pts[half:]), n0, rows[-1]["discharged_count"]


def run(rodem, dim, D, out, extra=()):
    sets = (overrides_2d if dim == 2 else overrides_3d)(D)
    sets += ["output.vtk_every=0", "output.checkpoint_every=0", "output.snapshots=[]", "output.stats_every=0.005",
             "simulation.duration=1.8"] + list(extra)
    cmd = [rodem, "run", f"data/hopper_{dim}d.toml", "--out", out, "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.time()
    subprocess.run(cmd, check=True)
    return time.time() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rodem", default="build/rodem")
    ap.add_argument("--fit", default="build/rodem_beverloo_fit")
    ap.add_argument("--out", default="results/beverloo")
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    a = ap.parse_args()
    report = ["# Beverloo study (`scripts/beverloo.sh`)", "",
              "Steady discharge rate W vs outlet width D; fit W = C (D - k d)^n (GSL, relative residuals).", ""]
    for dim in a.dims:
        base = os.path.join(a.out, f"{dim}d")
        os.makedirs(base, exist_ok=True)
        table = []
        for D in WIDTHS[dim]:
            out = os.path.join(base, f"D{D * 1e3:.0f}mm")
            wall = run(a.rodem, dim, D, out)
            w, w1, w2, n0, nd = steady(read_discharge(os.path.join(out, "discharge.csv")))
            table.append((D, w, w1, w2, n0, nd, wall))
            print(f"{dim}D D = {D * 1e3:.0f} mm: W = {w:.4g} kg/s (halves {w1:.4g}, {w2:.4g}), "
                  f"{nd:.0f}/{n0:.0f} rods out, {wall:.0f} s wall", flush=True)
        with open(os.path.join(base, "table.csv"), "w") as f:
            f.write("D,W,W_first_half,W_second_half,rods_at_opening,rods_discharged,wall_s\n")
            for r in table:
                f.write(",".join("%.6g" % x for x in r) + "\n")
        with open(os.path.join(base, "fit_input.txt"), "w") as f:
            for r in table:
                f.write("%.9g %.9g\n" % (r[0], r[1]))
        fit = subprocess.run([a.fit, os.path.join(base, "fit_input.txt"), str(D_SPHERE[dim]), str(N_EXPECTED[dim])],
                             capture_output=True, text=True)
        with open(os.path.join(base, "fit.txt"), "w") as f:
            f.write(fit.stdout + fit.stderr)
        vals = {ln.split()[0]: ln.split()[1:] for ln in fit.stdout.splitlines() if ln.strip()}
        # Bumpy vs superposed at the middle width: same d and length (N = 6 touching spheres).
        Dm = WIDTHS[dim][len(WIDTHS[dim]) // 2]
        bumpy = ["source.0.model=\"bumpy\"", "source.0.spheres=6" if dim == 2 else "source.0.spheres=4",
                 f"source.0.spacing={D_SPHERE[dim]}"]
        out = os.path.join(base, f"D{Dm * 1e3:.0f}mm_bumpy")
        wall = run(a.rodem, dim, Dm, out, bumpy)
        wb = steady(read_discharge(os.path.join(out, "discharge.csv")))
        ws = [r for r in table if r[0] == Dm][0]
        fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
        ax.plot([r[0] * 1e3 for r in table], [r[1] * 1e3 for r in table], "o", label="superposed, simulated")
        if "n" in vals and "C" in vals and "k" in vals:
            n, C, k = float(vals["n"][0]), float(vals["C"][0]), float(vals["k"][0])
            Ds = [WIDTHS[dim][0] * (1 + 0.01 * i) for i in range(int(100 * (WIDTHS[dim][-1] / WIDTHS[dim][0] - 1)) + 1)]
            ax.plot([x * 1e3 for x in Ds], [1e3 * C * max(x - k * D_SPHERE[dim], 0) ** n for x in Ds], "-",
                    label=f"fit: n = {n:.2f}, k = {k:.2f}")
        ax.plot([Dm * 1e3], [wb[0] * 1e3], "s", label="bumpy (same d, L)")
        ax.set_xlabel("outlet width D [mm]")
        ax.set_ylabel("steady flow rate W [g/s]")
        ax.set_title(f"{dim}D hopper: Beverloo scaling (expected n = {N_EXPECTED[dim]})")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(base, "beverloo.png"))
        report += [f"## {dim}D (d = {D_SPHERE[dim] * 1e3:.1f} mm)", "",
                   "| D [mm] | W [g/s] | W 1st half | W 2nd half | rods at opening | discharged | wall [s] |",
                   "|---|---|---|---|---|---|---|"]
        report += ["| %.0f | %.4g | %.4g | %.4g | %.0f | %.0f | %.0f |" % (r[0] * 1e3, r[1] * 1e3, r[2] * 1e3, r[3] * 1e3,
                                                                       r[4], r[5], r[6]) for r in table]
        report += ["", "Fit (value, standard error):", "", "```", fit.stdout.strip(), "```", "",
                   f"Expected n = {N_EXPECTED[dim]}; within +-0.3: "
                   + ("yes" if "n" in vals and abs(float(vals["n"][0]) - N_EXPECTED[dim]) <= 0.3 else "no"), "",
                   f"Bumpy vs superposed at D = {Dm * 1e3:.0f} mm: W = {wb[0] * 1e3:.4g} g/s vs {ws[1] * 1e3:.4g} g/s "
                   f"(ratio {wb[0] / ws[1] if ws[1] else float('nan'):.3f}; bumpy run {wall:.0f} s wall)", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(report) + "\n")
    print("\n".join(report))


if __name__ == "__main__":
    main()
