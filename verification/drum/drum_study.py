#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The dynamic angle of repose of rods in a rotating drum, against the Froude number.

Runs `rodem run data/drum_3d.toml` with overrides (the rod model, the drum's angular velocity
and its sign), reads bodies.csv, and measures the angle of the bed's free surface in each row
after the bed has settled (a line fitted through the highest rod centre of each slice across
the drum, over its middle half). Writes RESULTS/drum.csv (one row per run and sample time) and
RESULTS/drum_summary.csv (mean and spread of the angle per run), and draws RESULTS/drum.png.

  verification/drum/drum_study.py [--build build] [--out results/drum] [--quick | --froude | --models | --full]

--quick (the default): superposed rods, Fr = 0.01 and its reversed rotation, in a small drum
  with few rods and a soft contact: a few minutes on 2 cores.
--froude: the quick preset at Fr = 0.003, 0.01 (and reversed) and 0.03: about 15 minutes.
--models: the quick preset's drum with bumpy, superposed and spherocylinder rods at Fr = 0.003,
  0.01 (and reversed) and 0.03: about 20 minutes.
--full: bumpy (alpha 0.5), superposed and spherocylinder rods at Fr = 0.003, 0.01, 0.03, 0.1,
  each also reversed at Fr = 0.01: hours on 2 cores.
"""
import argparse
import csv
import math
import os
import subprocess
import sys

G = 9.81
R_MESH = 25.0  # data/drum.stl's radius in its own units (mm)

MODELS = {
    # the source's shape keys (d = 1 mm, length 2.5 mm end to end): bumpy (spheres touching),
    # superposed (alpha 0.5), spherocylinder
    "bumpy": 'model = "bumpy"\nspheres = 3\n',
    "superposed": 'model = "superposed"\nspheres = 4\nspacing = 0.5e-3\n',
    "spherocylinder": 'model = "spherocylinder"\nlength = 1.5e-3\n',
}
SHAPE = 'model = "superposed"           # the study replaces these three lines\nspheres = 4\nspacing = 0.5e-3            # m\n'


def scene_for(model, out):
    """data/drum_3d.toml with the source's rods of `model`, its mesh named by absolute path."""
    here = os.path.dirname(os.path.abspath(__file__))
    data = os.path.join(here, "..", "..", "data")
    text = open(os.path.join(data, "drum_3d.toml")).read()
    if SHAPE not in text:
        raise SystemExit("data/drum_3d.toml: the source's shape lines are not as the study expects")
    text = text.replace(SHAPE, MODELS[model])
    text = text.replace('file = "drum.stl"', 'file = "{}"'.format(os.path.abspath(os.path.join(data, "drum.stl"))))
    path = os.path.join(out, "drum_{}.toml".format(model))
    with open(path, "w") as f:
        f.write(text)
    return path


def omega_of(froude, radius):
    return math.sqrt(froude * G / radius)


def run(build, out, model, froude, sign, p):
    """One drum run with the preset p; returns its tag, directory and angular velocity."""
    w = sign * omega_of(froude, R_MESH * p["scale"])
    tag = "{}_Fr{:g}_{}".format(model, froude, "rev" if sign < 0 else "fwd")
    d = os.path.join(out, tag)
    sets = [
        "wall.0.angular_velocity=[0.0, {:.9g}, 0.0]".format(w),
        "wall.0.scale={:g}".format(p["scale"]),
        "source.0.region_min=[{}]".format(", ".join("{:g}".format(v) for v in p["region_min"])),
        "source.0.region_max=[{}]".format(", ".join("{:g}".format(v) for v in p["region_max"])),
        "simulation.duration={:g}".format(p["duration"]),
        "source.0.rate={:g}".format(p["rate"]),
        "source.0.stop={:g}".format(p["stop"]),
        "material.0.stiffness={:g}".format(p["stiffness"]),
        "output.every={}".format(p["every"]),
        "output.vtk_every=0",
        "output.contact_forces=false",
        "output.wall_forces_every=0",
    ]
    cmd = [os.path.join(build, "rodem"), "run", scene_for(model, out), "--out", d, "--overwrite"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return tag, d, w


def surface_angle(rows):
    """Angle [deg] of the free surface from the rod centres (x, z) of one time: the highest
    centre in each of 12 slices over the middle half of the bed's x extent, a least-squares
    line through them; positive when the surface rises towards -x."""
    xs = [r[0] for r in rows]
    lo, hi = min(xs), max(xs)
    a, b = lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo)
    n = 12
    top = {}
    for x, z in rows:
        if a <= x <= b:
            k = min(n - 1, int((x - a) / (b - a) * n))
            if k not in top or z > top[k][1]:
                top[k] = (x, z)
    pts = list(top.values())
    if len(pts) < 4:
        return float("nan")
    mx = sum(p[0] for p in pts) / len(pts)
    mz = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxz = sum((p[0] - mx) * (p[1] - mz) for p in pts)
    return -math.degrees(math.atan(sxz / sxx))


def angles(run_dir, t_settle):
    by_t = {}
    with open(os.path.join(run_dir, "bodies.csv")) as f:
        for row in csv.DictReader(f):
            t = float(row["t"])
            if t >= t_settle:
                by_t.setdefault(t, []).append((float(row["x"]), float(row["z"])))
    return [(t, surface_angle(by_t[t])) for t in sorted(by_t)]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", default="build")
    p.add_argument("--out", default="results/drum")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    g.add_argument("--froude", action="store_true")
    g.add_argument("--models", action="store_true", help="the quick drum with each rod model at three rates")
    p.add_argument("--no-run", action="store_true", help="analyse the runs already in --out")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.full:
        # The scene's drum (R = 25 mm, 12 mm long), 800 rods, its contact: hours on 2 cores.
        cases = [(m, fr, 1) for m in MODELS for fr in (0.003, 0.01, 0.03, 0.1)]
        cases += [(m, 0.01, -1) for m in MODELS]
        p = dict(scale=0.001, region_min=(-0.012, -0.005, -0.012), region_max=(0.012, 0.005, 0.012), duration=6.0,
                 rate=2000.0, stop=0.4, stiffness=2.0e3, every=20000, t_settle=1.5)
    else:
        # A drum half the size (R = 12.5 mm, 6 mm long), 300 rods, a softer contact.
        cases = [("superposed", 0.01, 1), ("superposed", 0.01, -1)]
        if a.froude:  # and two more rotation rates
            cases = [("superposed", 0.003, 1)] + cases + [("superposed", 0.03, 1)]
        if a.models:  # bumpy, superposed and spherocylinder rods at three rates, and reversed
            cases = [(m, fr, 1) for m in MODELS for fr in (0.003, 0.01, 0.03)] + [(m, 0.01, -1) for m in MODELS]
        p = dict(scale=0.0005, region_min=(-0.007, -0.0015, -0.005), region_max=(0.007, 0.0015, 0.007), duration=1.2,
                 rate=1500.0, stop=0.2, stiffness=5.0e2, every=10000, t_settle=0.5)
    rows, summary = [], []
    for model, fr, sign in cases:
        if a.no_run:
            w = sign * omega_of(fr, R_MESH * p["scale"])
            d = os.path.join(a.out, "{}_Fr{:g}_{}".format(model, fr, "rev" if sign < 0 else "fwd"))
        else:
            _, d, w = run(a.build, a.out, model, fr, sign, p)
        series = [(t, ang) for t, ang in angles(d, p["t_settle"]) if not math.isnan(ang)]
        for t, ang in series:
            rows.append((model, fr, sign, w, t, ang))
        vals = [ang for _, ang in series]
        mean = sum(vals) / len(vals) if vals else float("nan")
        sd = math.sqrt(sum((v - mean) ** 2 for v in vals) / max(1, len(vals) - 1)) if vals else float("nan")
        half = len(vals) // 2
        first = sum(vals[:half]) / half if half else float("nan")
        second = sum(vals[half:]) / (len(vals) - half) if len(vals) > half else float("nan")
        summary.append((model, fr, sign, w, len(vals), mean, sd, first, second))
        print("{:15s} Fr = {:<6g} omega = {:+.3f} rad/s: angle {:+.1f} deg (sd {:.1f} over {} samples; "
              "first half {:+.1f}, second half {:+.1f})".format(model, fr, w, mean, sd, len(vals), first, second))
    with open(os.path.join(a.out, "drum.csv"), "w") as f:
        f.write("model,froude,sign,omega,t,angle_deg\n")
        for r in rows:
            f.write("{},{:g},{},{:.6g},{:.6g},{:.4f}\n".format(*r))
    with open(os.path.join(a.out, "drum_summary.csv"), "w") as f:
        f.write("model,froude,sign,omega,samples,angle_mean_deg,angle_sd_deg,angle_first_half_deg,angle_second_half_deg\n")
        for r in summary:
            f.write("{},{:g},{},{:.6g},{},{:.4f},{:.4f},{:.4f},{:.4f}\n".format(*r))
    plot(a.out, summary, rows)


def plot(out, summary, rows):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot", file=sys.stderr)
        return
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for model in MODELS:
        pts = sorted((fr, mean * sign) for m, fr, sign, _, _, mean, *_ in summary if m == model and sign > 0)
        if pts:
            ax1.semilogx([p[0] for p in pts], [p[1] for p in pts], "o-", label=model)
        rev = [(fr, -mean) for m, fr, sign, _, _, mean, *_ in summary if m == model and sign < 0]
        if rev:
            ax1.semilogx([p[0] for p in rev], [p[1] for p in rev], "x", label=model + " reversed (sign flipped)")
    ax1.set_xlabel("Froude number omega^2 R / g")
    ax1.set_ylabel("dynamic angle of repose [deg]")
    ax1.legend(fontsize=7)
    for model, fr, sign, *_ in summary:
        ts = [(t, ang) for m, f, s, _, t, ang in rows if m == model and f == fr and s == sign]
        ax2.plot([t for t, _ in ts], [ang for _, ang in ts], ".-", label="{} Fr {:g} {}".format(model, fr, "rev" if sign < 0 else ""))
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("surface angle [deg]")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "drum.png"), dpi=120)


if __name__ == "__main__":
    main()
