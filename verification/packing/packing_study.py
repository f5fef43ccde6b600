#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Random jammed packings of frictionless rods (docs/verification.md, "Jammed packings"): the jamming
fraction phi_J of spheres, spherocylinders, superposed and bumpy rods, in 3D, with `rodem run`.

Each packing: rods placed at random (positions and orientations, no overlap) at phi = 0.25 in a cube
periodic on every axis, frictionless, linear contacts (k_n), restitution 0.2; the box compressed by
the isotropic pressure control to p d / k_n = 1e-2 (a fast quench from a random state, as O'Hern
et al., PRE 68, 011306, 2003), then the target lowered stage by stage (each stage a run that
continues the last one's final_state.csv) down to the preset's lowest p d / k_n. At each stage, once
the kinetic energy and the pressure have settled: phi and the contacts per rod. phi_J is the linear
fit of phi against p d / k_n over the stages at p d / k_n <= 1e-3 extrapolated to p = 0 (linear
contacts: phi - phi_J is proportional to p), its error the standard error over the packings.

  verification/packing/packing_study.py --preset quick --out results     # main job (~3 min on 2 cores)
  verification/packing/packing_study.py --preset medium --out results/packing_medium   # (~30 min)
  verification/packing/packing_study.py --preset full --out results/packing_full   # the whole study (10-20 h)
Options: --models (a subset, by label), --packings, --min-bodies, --compression (a slower first
quench), --settle (longer stages), --reuse (keep the stages that finished).
Writes OUT/packing.csv, OUT/packing.md, OUT/packing.png and OUT/packing_runs/<case>/<packing>/.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

D = 1e-3          # rod diameter [m]
RHO = 1000.0      # density [kg/m^3]
K_N = 100.0       # normal stiffness [N/m]: k_n / d = 1e5 Pa
E_REST = 0.2      # restitution: the contacts dissipate the kinetic energy
PHI_START = 0.25  # random placement (bumpy rods: lower, see packing())
T0 = math.sqrt(RHO * D ** 3 / K_N)  # time unit [s] (a sphere's contact time is 1.6 T0)
# The control's response time to the bulk modulus (a few tenths of k_n / d) is pressure_time x p /
# (3 x modulus): pressure_time = CONTROL x T0 x k_n / (p d) keeps it about CONTROL T0 at every p,
# slow against the sound's crossing of the box (a few T0), so the box does not ring.
CONTROL = 15.0
MAX_EXTENSIONS = 4

# Models: (kind, aspect L/D, alpha) with L the core length between the end sphere centres (cap
# centres for a spherocylinder), so the tip-to-tip length is (1 + L/D) d.
PRESETS = {
    # Spheres, and at L/D = 0.45 (the published maximum) the spherocylinder and two superposed rods
    # (alpha 0.5 rounds to the dimer of alpha 0.55, 0.75 to three spheres, alpha 0.775).
    "quick": dict(models=[("sphere", 0.0, None), ("spherocylinder", 0.45, None), ("superposed", 0.45, 0.5),
                          ("superposed", 0.45, 0.75)],
                  packings=3, min_bodies=100, stages=[1e-2, 1e-3, 1e-4], settle=0.5),
    # What this machine ran (docs/verification.md): spherocylinders up to L/D = 2, the sphere
    # models at L/D = 2 and 1 (alpha 0 = bumpy, 0.25 (L/D = 2 only: at 1 it is the bumpy
    # dimer), 0.5, 0.75, 0.9) and 0.45, dimers, 3 packings down to p d / k_n = 1e-4.
    "medium": dict(models=[("sphere", 0.0, None)]
                   + [("spherocylinder", a, None) for a in (0.25, 0.45, 0.75, 1.0, 1.5, 2.0)]
                   + [("superposed", 0.45, al) for al in (0.5, 0.75)]
                   + [("superposed", 1.0, al) for al in (0.5, 0.75, 0.9)]
                   + [("superposed", 2.0, al) for al in (0.25, 0.5, 0.75, 0.9)]
                   + [("bumpy", a, None) for a in (1.0, 2.0)] + [("dimer", a, None) for a in (0.25, 0.75)],
                   packings=3, min_bodies=100, stages=[1e-2, 1e-3, 1e-4]),
    "full": dict(models=[("sphere", 0.0, None)]
                 + [("spherocylinder", a, None) for a in (0.25, 0.45, 0.75, 1.0, 1.5, 2.0)]
                 + [("superposed", a, al) for a in (0.45, 1.0, 2.0) for al in (0.25, 0.5, 0.75, 0.9)]
                 + [("bumpy", a, None) for a in (1.0, 2.0)]
                 + [("dimer", a, None) for a in (0.25, 0.75)],
                 packings=5, min_bodies=400, stages=[1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5]),
}
REFERENCE = dict(sphere=0.64, sc_max=0.721, sc_max_err=0.001, sc_max_at=0.45, sc_max_at_err=0.05,
                 baule_sc=0.731, baule_dimer=0.707)


def geometry(kind, aspect, alpha):
    """spheres N, spacing s [m], core length [m], the actual alpha (1 - s / d) and a label."""
    core = aspect * D
    if kind == "sphere":
        return dict(model="sphere", spheres=1, spacing=D, length=0.0, alpha=1.0, label="sphere")
    if kind == "spherocylinder":
        return dict(model="spherocylinder", spheres=1, spacing=D, length=core, alpha=1.0, label=f"spherocylinder {aspect:g}")
    if kind == "dimer":  # two fused spheres: a superposed rod of two
        return dict(model="superposed", spheres=2, spacing=core, length=0.0, alpha=1.0 - aspect, label=f"dimer {aspect:g}")
    if kind == "bumpy":  # touching spheres, as many as the length holds
        n = max(1, int(round(aspect)))
        return dict(model="bumpy", spheres=n + 1, spacing=core / n, length=0.0, alpha=1.0 - aspect / n,
                    label=f"bumpy {aspect:g}")
    intervals = max(1, int(round(aspect / (1.0 - alpha))))
    s = core / intervals
    return dict(model="superposed", spheres=intervals + 1, spacing=s, length=0.0, alpha=1.0 - s / D,
                label=f"superposed {alpha:g} at {aspect:g}")


def body_volume(g):
    """Solid volume of one body [m^3] (the union of its spheres; a capsule's exact volume)."""
    r = 0.5 * D
    if g["model"] == "spherocylinder":
        return math.pi * r * r * g["length"] + 4.0 / 3.0 * math.pi * r ** 3
    n, s = g["spheres"], g["spacing"]
    if n == 1:
        return 4.0 / 3.0 * math.pi * r ** 3
    h = min(s, 2 * r)  # each overlap of neighbours removes two caps of height r - s/2
    cap = math.pi * (r - 0.5 * h) ** 2 * (2 * r + 0.5 * h) / 3.0 if s < 2 * r else 0.0
    return n * 4.0 / 3.0 * math.pi * r ** 3 - 2 * (n - 1) * cap


def body_count(g, preset, phi_end=0.75):
    """Bodies of a packing: at least the preset's, and enough that the jammed box keeps 1.2 times
    the smallest length the scene check allows (3 neighbour cells, 2 x (rod + skin))."""
    tip = (g["spheres"] - 1) * g["spacing"] + D if g["model"] != "spherocylinder" else g["length"] + D
    cell = (g["length"] + D if g["model"] == "spherocylinder" else D) + 0.2 * D
    need = 1.2 * max(2.0 * (tip + 0.2 * D), 3.0 * cell)
    return max(preset["min_bodies"], math.ceil(need ** 3 * phi_end / body_volume(g)))


def segment_distance(p1, q1, p2, q2):
    """Distances between the segments p1-q1 (arrays of n) and p2-q2 (Ericson, sec. 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = (d1 * d1).sum(-1), (d2 * d2).sum(-1), (d2 * r).sum(-1)
    c, b = (d1 * r).sum(-1), (d1 * d2).sum(-1)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-30 * np.maximum(a * e, 1e-300), np.clip((b * f - c * e) / denom, 0, 1), 0.0)
        s = np.where(a > 0, s, 0.0)
        t = np.where(e > 0, (b * s + f) / np.where(e > 0, e, 1.0), 0.0)
        s = np.where(t < 0, np.where(a > 0, np.clip(-c / np.where(a > 0, a, 1.0), 0, 1), 0.0), s)
        s = np.where(t > 1, np.where(a > 0, np.clip((b - c) / np.where(a > 0, a, 1.0), 0, 1), 0.0), s)
        t = np.clip(t, 0, 1)
    return np.linalg.norm(p1 + d1 * s[..., None] - p2 - d2 * t[..., None], axis=-1)


def random_packing(g, n, side, rng):
    """n bodies at random in the cube [0, side)^3, none overlapping (their capsule hulls at least
    0.05 d apart, nearest image), isotropic axes: centres and unit axes."""
    half = 0.5 * ((g["spheres"] - 1) * g["spacing"] if g["model"] != "spherocylinder" else g["length"])
    centres, axes = np.zeros((0, 3)), np.zeros((0, 3))
    tries = 0
    while len(centres) < n:
        tries += 1
        if tries > 2000 * n:
            raise RuntimeError("random placement failed")
        x = rng.uniform(0, side, 3)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        if len(centres):
            dx = x - centres
            dx -= side * np.round(dx / side)
            near = np.linalg.norm(dx, axis=1) < 2 * half + 1.05 * D
            if near.any():
                c2 = x - dx[near]  # the other bodies' nearest images
                a2 = axes[near]
                dist = segment_distance(np.broadcast_to(x - half * u, c2.shape), np.broadcast_to(x + half * u, c2.shape),
                                        c2 - half * a2, c2 + half * a2)
                if (dist < 1.05 * D).any():
                    continue
        centres, axes = np.vstack([centres, x]), np.vstack([axes, u])
    return centres, axes


def shape_lines(g):
    lines = ['material = "rod"', f'model = "{g["model"]}"', f"diameter = {D!r}"]
    if g["model"] == "spherocylinder":
        lines.append(f"length = {g['length']!r}")
    elif g["model"] != "sphere":
        lines += [f"spheres = {g['spheres']}", f"spacing = {g['spacing']!r}"]
    return lines


def scene_text(g, box, rods, p_star, duration, slower=1.0):
    """A stage's scene: the box [0, box)^3, its rods (dicts with x, a and, continuing, v, w) and the
    target pressure p = p_star k_n / d; slower: the control's time times this."""
    p = p_star * K_N / D
    lines = ["[simulation]", "dimension = 3", f"duration = {duration:.9g}", "steps_per_contact = 25",
             "start_overlap = 0.09",  # (a compressed state's contacts overlap by about p d / k_n)
             "periodic = [true, true, true]", "box_min = [0.0, 0.0, 0.0]", f"box_max = [{box!r}, {box!r}, {box!r}]",
             f"pressure = {p!r}", f"pressure_time = {slower * CONTROL * T0 / p_star!r}", "",
             "[[material]]", 'name = "rod"', f"density = {RHO}", f"stiffness = {K_N}", f"restitution = {E_REST}", ""]
    shape = shape_lines(g)
    for r in rods:
        x, a = r["x"], r["a"]
        lines += ["[[rod]]", *shape, f"position = [{x[0]!r}, {x[1]!r}, {x[2]!r}]", f"axis = [{a[0]!r}, {a[1]!r}, {a[2]!r}]"]
        if "v" in r:
            v, w = r["v"], r["w"]
            lines += [f"velocity = [{v[0]!r}, {v[1]!r}, {v[2]!r}]", f"angular_velocity = [{w[0]!r}, {w[1]!r}, {w[2]!r}]"]
        lines.append("")
    return "\n".join(lines)


def sphere_centres(g, x, a):
    """Every sphere centre (N rods x spheres x 3), or for a spherocylinder its two cap centres."""
    if g["model"] == "spherocylinder":
        o = np.array([-0.5, 0.5]) * g["length"]
    else:
        o = (np.arange(g["spheres"]) - 0.5 * (g["spheres"] - 1)) * g["spacing"]
    return x[:, None, :] + o[None, :, None] * a[:, None, :]


def contacts(g, x, a, side):
    """Contacts per body: bodies touching (surfaces within 1e-9 d), nearest image; a pair of
    bodies is one contact however many of their spheres touch."""
    n = len(x)
    dx = x[None, :, :] - x[:, None, :]
    dx -= side * np.round(dx / side)
    ends = sphere_centres(g, np.zeros_like(x), a)  # offsets from the centre
    i, j = np.triu_indices(n, 1)
    reach = (g["length"] if g["model"] == "spherocylinder" else (g["spheres"] - 1) * g["spacing"]) + D
    close = np.linalg.norm(dx[i, j], axis=1) < reach * (1 + 1e-9)
    i, j = i[close], j[close]
    if g["model"] == "spherocylinder":
        dist = segment_distance(ends[i, 0], ends[i, -1], dx[i, j] + ends[j, 0], dx[i, j] + ends[j, -1])
    else:
        diff = dx[i, j][:, None, None, :] + ends[j][:, None, :, :] - ends[i][:, :, None, :]
        dist = np.linalg.norm(diff, axis=-1).reshape(len(i), -1).min(axis=1)
    touching = dist < D * (1.0 - 1e-9)
    z = np.zeros(n, dtype=int)
    np.add.at(z, i[touching], 1)
    np.add.at(z, j[touching], 1)
    pairs = list(zip(i[touching], j[touching]))
    return z, pairs


def non_rattlers(z, pairs, need):
    """Bodies left after removing, again and again, those with fewer than `need` contacts among
    the bodies left (O'Hern et al.'s rattlers)."""
    keep = np.ones(len(z), dtype=bool)
    while True:
        zz = np.zeros(len(z), dtype=int)
        for i, j in pairs:
            if keep[i] and keep[j]:
                zz[i] += 1
                zz[j] += 1
        drop = keep & (zz < need)
        if not drop.any():
            return keep, zz
        keep &= ~drop


def read_rows(path):
    with open(path) as f:
        return [dict((k, float(v)) for k, v in r.items()) for r in csv.DictReader(f)]


def run_stage(args, case_dir, name, text):
    """Runs one stage's scene; returns its output directory (or raises with rodem's message)."""
    d = os.path.join(case_dir, name)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "scene.toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(d, "out")
    if args.reuse and os.path.exists(os.path.join(out, "summary.json")):
        return out
    check = subprocess.run([args.rodem, "check", path], capture_output=True, text=True)
    steps = next((int(w[0]) for w in (l.split() for l in check.stdout.splitlines())
                  if len(w) > 1 and w[1] == "steps" and w[0].isdigit()), None)
    if check.returncode != 0 or steps is None:
        raise RuntimeError((check.stderr or check.stdout).strip()[-300:] or "rodem check failed")
    r = subprocess.run([args.rodem, "run", path, "--out", out, "--overwrite", "--quiet", "--force", "--threads", "1",
                        "--set", f"output.stress_every={max(1, steps // 200)}"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError((r.stderr or r.stdout).strip()[-300:] or f"rodem run: exit code {r.returncode}")
    return out


def packing(args, preset, g, n, seed, case_dir):
    """One packing through every stage: per stage p*, phi, p / target, kinetic energy per body over
    p d^3, contacts per body (all, and without rattlers) and the rattler fraction."""
    mass = RHO * body_volume(g)
    # (a bumpy rod's capsule hull is a third larger than the rod: the placement keeps the hulls,
    # 0.05 d apart, at most at phi 0.3, where random placement still succeeds)
    half = 0.5 * ((g["spheres"] - 1) * g["spacing"] if g["model"] != "spherocylinder" else g["length"])
    hull = math.pi * (0.5 * 1.05 * D) ** 2 * 2 * half + math.pi / 6 * (1.05 * D) ** 3
    side = max(n * body_volume(g) / PHI_START, n * hull / 0.3) ** (1.0 / 3.0)
    rng = np.random.default_rng(seed)
    x, a = random_packing(g, n, side, rng)
    rods = [dict(x=x[k], a=a[k]) for k in range(n)]
    box = side
    stages, phi_prev = [], PHI_START
    dof = 3 if g["model"] == "sphere" else 5
    for k, p_star in enumerate(preset["stages"]):
        p = p_star * K_N / D
        t_i = D * math.sqrt(RHO / p)
        if k == 0:  # compression from the start at the control's rate 1 / pressure_time
            phi_prev = n * body_volume(g) / side ** 3
            duration = (1.2 * math.log(0.75 / phi_prev) / 3.0 * args.compression * CONTROL * T0 / p_star
                        + args.settle * 200 * T0)
        else:  # (the box settles within about 100 T0; rearrangements take a few inertial times t_i)
            duration = args.settle * (200 * T0 + 3 * t_i)
        # A stage is run on (a run continuing the last) until settled over its last fifth: the mean
        # pressure within 2 % of the target, its spread under 2 %, the kinetic energy per body under
        # 1e-4 p d^3; at most MAX_EXTENSIONS more runs of 200 T0 + 3 t_i.
        for extension in range(MAX_EXTENSIONS + 1):
            name = f"stage{k}_p{p_star:g}" + (f"_more{extension}" if extension else "")
            slower = args.compression if k == 0 else 1.0
            out = run_stage(args, case_dir, name, scene_text(g, box, rods, p_star, duration, slower))
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
            box = summary["box_max"][0]
            final = read_rows(os.path.join(out, "final_state.csv"))
            rods = [dict(x=[r["x"], r["y"], r["z"]], a=[r["ax"], r["ay"], r["az"]], v=[r["vx"], r["vy"], r["vz"]],
                         w=[r["wx"], r["wy"], r["wz"]]) for r in final]
            st = read_rows(os.path.join(out, "stress.csv"))
            tail = st[int(0.8 * len(st)):]
            phi = float(np.mean([s["packing_fraction"] for s in tail]))
            p_ratio = float(np.mean([s["pressure"] for s in tail])) / p
            p_spread = float(np.std([s["pressure"] for s in tail])) / p
            ke = sum(0.5 * mass * (r["v"][0] ** 2 + r["v"][1] ** 2 + r["v"][2] ** 2) for r in rods) / n
            if abs(p_ratio - 1.0) < 0.02 and p_spread < 0.02 and ke < 1e-4 * p * D ** 3:
                break
            duration = 200 * T0 + 3 * t_i
        xs = np.array([r["x"] for r in rods])
        axs = np.array([r["a"] for r in rods])
        z, pairs = contacts(g, xs, axs / np.linalg.norm(axs, axis=1)[:, None], box)
        keep, zz = non_rattlers(z, pairs, dof + 1)
        stages.append(dict(p_star=p_star, phi=phi, p_ratio=p_ratio, p_spread=p_spread, ke=ke / (p * D ** 3),
                           extensions=extension,
                           z=float(z.mean()), z_nr=float(zz[keep].mean()) if keep.any() else float("nan"),
                           rattlers=float(1.0 - keep.mean()), box=box))
        phi_prev = phi
    low = [s for s in stages if s["p_star"] <= 1e-3 * (1 + 1e-9)]
    if len(low) >= 2:
        fit = np.polyfit([s["p_star"] for s in low], [s["phi"] for s in low], 1)
        phi_j = float(fit[1])
    else:
        phi_j = low[-1]["phi"] if low else stages[-1]["phi"]
    return dict(seed=seed, phi_j=phi_j, stages=stages)


def run_case(args, preset, model):
    kind, aspect, alpha = model
    g = geometry(kind, aspect, alpha)
    n = body_count(g, preset)
    case = g["label"].replace(" ", "_")
    res = dict(kind=kind, aspect=aspect, alpha_nominal=alpha, alpha=g["alpha"], spheres=g["spheres"], label=g["label"],
               bodies=n, error="", packings=[])

    def one(seed):
        return packing(args, preset, g, n, seed, os.path.join(args.out, "packing_runs", case, f"seed{seed}"))

    try:
        res["packings"] = [one(seed) for seed in range(1, preset["packings"] + 1)]
    except (RuntimeError, OSError, KeyError, ValueError) as e:
        res["error"] = str(e)[-300:]
        return res
    pj = np.array([p["phi_j"] for p in res["packings"]])
    res["phi_j"] = float(pj.mean())
    res["phi_j_err"] = float(pj.std(ddof=1) / math.sqrt(len(pj))) if len(pj) > 1 else float("nan")
    last = [p["stages"][-1] for p in res["packings"]]
    res["extensions"] = int(sum(s["extensions"] for p in res["packings"] for s in p["stages"]))
    for key in ("z", "z_nr", "rattlers", "ke", "p_ratio", "p_spread"):
        res[key] = float(np.nanmean([s[key] for s in last]))  # (z_nr: nan where every body rattles)
    res["phi_low"] = float(np.mean([s["phi"] for s in last]))
    res["p_star_low"] = last[0]["p_star"]
    return res


def plot(path, res, shear_csv):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ok = [r for r in res if not r["error"]]
    sc = sorted([r for r in ok if r["kind"] in ("sphere", "spherocylinder")], key=lambda r: r["aspect"])
    ax[0].errorbar([r["aspect"] for r in sc], [r["phi_j"] for r in sc], yerr=[r["phi_j_err"] for r in sc], marker="o",
                   capsize=3, label="spherocylinders (this study)")
    for kind, mk in (("superposed", "s"), ("bumpy", "^"), ("dimer", "D")):
        pts = [r for r in ok if r["kind"] == kind]
        if pts:
            ax[0].errorbar([r["aspect"] for r in pts], [r["phi_j"] for r in pts], yerr=[r["phi_j_err"] for r in pts],
                           marker=mk, ls="none", capsize=3, label=kind)
    ax[0].errorbar([REFERENCE["sc_max_at"]], [REFERENCE["sc_max"]], xerr=[REFERENCE["sc_max_at_err"]],
                   yerr=[REFERENCE["sc_max_err"]], marker="*", ms=12, color="k", ls="none",
                   label="published maximum (spherocylinders)")
    ax[0].plot([0], [REFERENCE["sphere"]], marker="P", ms=10, color="grey", ls="none", label="random close packing 0.64")
    ax[0].axhline(REFERENCE["baule_sc"], color="k", ls=":", lw=0.8, label="mean-field max, spherocylinders 0.731")
    ax[0].axhline(REFERENCE["baule_dimer"], color="tab:red", ls=":", lw=0.8, label="mean-field max, dimers 0.707")
    ax[0].set_xlabel("aspect ratio L/D (core length / diameter)"), ax[0].set_ylabel("phi_J")
    ax[0].legend(fontsize=7), ax[0].set_title("jamming fraction (frictionless)")
    for aspect in sorted({r["aspect"] for r in ok if r["kind"] in ("superposed", "bumpy")}):
        pts = sorted([r for r in ok if r["aspect"] == aspect and "packing_error" in r and r["kind"] != "spherocylinder"],
                     key=lambda r: r["alpha"])
        if pts:
            ax[1].errorbar([r["alpha"] for r in pts], [100 * r["packing_error"] for r in pts],
                           yerr=[100 * r["packing_error_err"] for r in pts], marker="o", capsize=3,
                           label=f"packing error, L/D = {aspect:g}")
    if shear_csv and os.path.exists(shear_csv):
        with open(shear_csv) as f:
            flow = [r for r in csv.DictReader(f) if r["model"] != "spherocylinder" and r["flow_error"] not in ("", "nan")]
        for mu in sorted({r["mu_p"] for r in flow}):
            pts = sorted([(float(r["alpha"]), 100 * float(r["flow_error"])) for r in flow if r["mu_p"] == mu])
            ax[1].plot(*zip(*pts), marker="x", ls="--", label=f"friction error in flow, mu_p = {mu} (shear study)")
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set_xlabel("alpha (0 = bumpy, 1 = spherocylinder)"), ax[1].set_ylabel("error vs spherocylinder [%]")
    if ax[1].get_legend_handles_labels()[0]:
        ax[1].legend(fontsize=7)
    ax[1].set_title("packing error of the sphere models")
    for r in ok:
        p0 = r["packings"][0]["stages"]
        ax[2].plot([s["p_star"] for s in p0], [s["phi"] for s in p0], marker=".", label=r["label"])
    ax[2].set_xscale("log"), ax[2].set_xlabel("p d / k_n"), ax[2].set_ylabel("phi (first packing)")
    ax[2].legend(fontsize=6), ax[2].set_title("phi against pressure, stage by stage")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def markdown(args, preset, res):
    f3 = lambda v, e: "n/a" if not np.isfinite(v) else (f"{v:.4f} ± {e:.4f}" if np.isfinite(e) else f"{v:.4f}")
    md = [f"Preset `{args.preset}`: frictionless rods of diameter d in a periodic cube, linear contacts, e = {E_REST}, "
          f"random at phi = {PHI_START} (bumpy rods: their hulls at 0.3), compressed by the isotropic pressure control to p d / k_n = "
          f"{preset['stages'][0]:g}, then held at p d / k_n = {', '.join(f'{p:g}' for p in preset['stages'][1:])}; "
          f"phi_J: the linear fit of phi over p d / k_n <= 1e-3, at p = 0; ± = standard error over "
          f"{preset['packings']} packings; Z: contacts per body at the lowest pressure, Z_nr without the rattlers "
          f"(fewer than dof + 1 contacts: 4 for spheres, 6 for rods), isostatic 6 (spheres) and 10 (rods); "
          f"packing error: phi_J / phi_J(spherocylinder of the same L/D) - 1; KE: translational, per body. "
          + (f"Stages {args.settle:g} times the medium preset's length. " if args.settle != 1.0 else "")
          + (f"The first compression {args.compression:g} times slower. " if args.compression != 1.0 else "")
          + f"`verification/packing/packing_study.py --preset {args.preset}"
          + (f" --compression {args.compression:g}" if args.compression != 1.0 else "")
          + (" --models " + " ".join(f"'{m}'" for m in args.models) if args.models else "") + "`.", "",
          "| model | L/D | alpha | spheres | bodies | phi_J | phi at lowest p | p / target, spread | KE / (p d^3) | Z | Z_nr | rattlers | packing error | reference |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res:
        if r["error"]:
            md.append(f"| {r['label']} | {r['aspect']:g} | | | {r['bodies']} | failed: {r['error'][:80]} | | | | | | | | |")
            continue
        ref = ""
        if r["kind"] == "sphere":
            ref = f"0.64 (random close packing): {r['phi_j'] - 0.64:+.4f}"
        elif r["kind"] == "spherocylinder" and abs(r["aspect"] - 0.45) < 1e-9:
            ref = f"0.721 (published maximum): {r['phi_j'] - 0.721:+.4f}"
        elif r["kind"] == "dimer" or (r["kind"] == "superposed" and r["spheres"] == 2):
            ref = f"0.707 (mean-field dimer maximum): {r['phi_j'] - 0.707:+.4f}"
        err = ("(reference)" if r["kind"] in ("spherocylinder", "sphere") else
               f"{100 * r['packing_error']:+.2f} % ± {100 * r['packing_error_err']:.2f}" if "packing_error" in r else "")
        md.append(f"| {r['label']} | {r['aspect']:g} | {r['alpha']:.2f} | {r['spheres']} | {r['bodies']} | "
                  f"{f3(r['phi_j'], r['phi_j_err'])} | {r['phi_low']:.4f} | {r['p_ratio']:.3f}, {r['p_spread']:.3f} | "
                  f"{r['ke']:.2g} | {r['z']:.2f} | {r['z_nr']:.2f} | {100 * r['rattlers']:.1f} % | {err} | {ref} |")
    sc = sorted([r for r in res if r["kind"] in ("sphere", "spherocylinder") and not r["error"]], key=lambda r: r["aspect"])
    if len(sc) >= 3:
        k = max(1, min(len(sc) - 2, int(np.argmax([r["phi_j"] for r in sc]))))
        three = sc[k - 1:k + 2]  # (the highest point and its neighbours)
        c = np.polyfit([r["aspect"] for r in three], [r["phi_j"] for r in three], 2)
        at = -c[1] / (2 * c[0]) if c[0] < 0 else float("nan")
        md += ["", f"Spherocylinders' maximum (the parabola through the highest point and its neighbours): "
                   f"phi_J = {np.polyval(c, at):.4f} at L/D = {at:.2f} (published: 0.721 ± 0.001 at 0.45 ± 0.05)."
               if np.isfinite(at) else "Spherocylinders: no maximum inside the aspect ratios run."]
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", choices=sorted(PRESETS), default="quick")
    ap.add_argument("--out", default="results")
    ap.add_argument("--rodem", default=os.path.join(ROOT, "build", "rodem"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--packings", type=int, help="packings per model (default: the preset's)")
    ap.add_argument("--min-bodies", type=int, help="bodies per packing at least (default: the preset's)")
    ap.add_argument("--reuse", action="store_true", help="keep the stages that finished")
    ap.add_argument("--settle", type=float, default=None,
                    help="stage durations times this (default: the preset's, 0.5 for quick, else 1)")
    ap.add_argument("--compression", type=float, default=1.0,
                    help="the first compression's control time (so its duration) times this: a slower quench")
    ap.add_argument("--models", nargs="*", help="only these models of the preset, by label (e.g. 'sphere')")
    ap.add_argument("--shear-csv", default=None, help="the shear study's shear_flow.csv, for its friction errors")
    args = ap.parse_args()
    preset = dict(PRESETS[args.preset])
    if args.packings:
        preset["packings"] = args.packings
    if args.min_bodies:
        preset["min_bodies"] = args.min_bodies
    if args.settle is None:  # (the quick preset's stages are half as long: the settling test extends them)
        args.settle = preset.get("settle", 1.0)
    models, shapes = [], set()
    if args.models:
        preset["models"] = [m for m in preset["models"] if geometry(*m)["label"] in args.models]
    for m in preset["models"]:  # (e.g. alpha 0.25 at L/D = 1 rounds to the bumpy dimer: run once)
        g = geometry(*m)
        key = (g["model"], g["spheres"], round(g["spacing"] / D, 9), round(g["length"] / D, 9))
        if key not in shapes:
            shapes.add(key)
            models.append(m)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        res = list(pool.map(lambda m: run_case(args, preset, m), models))
    ref = {r["aspect"]: r for r in res if r["kind"] in ("spherocylinder", "sphere") and not r["error"]}
    for r in res:
        c = ref.get(r["aspect"])
        if c and not r["error"] and r["kind"] not in ("spherocylinder", "sphere"):
            r["packing_error"] = r["phi_j"] / c["phi_j"] - 1.0
            r["packing_error_err"] = (r["phi_j"] / c["phi_j"]) * math.hypot(r["phi_j_err"] / r["phi_j"], c["phi_j_err"] / c["phi_j"])
    os.makedirs(args.out, exist_ok=True)
    cols = ["label", "kind", "aspect", "alpha", "spheres", "bodies", "phi_j", "phi_j_err", "phi_low", "p_star_low",
            "p_ratio", "p_spread", "ke", "extensions", "z", "z_nr", "rattlers", "packing_error", "packing_error_err",
            "error"]
    tmp = os.path.join(args.out, "packing.csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in res:
            w.writerow(r)
    os.replace(tmp, os.path.join(args.out, "packing.csv"))
    md = markdown(args, preset, res)
    with open(os.path.join(args.out, "packing.md.tmp"), "w") as f:
        f.write("\n".join(md) + "\n")
    os.replace(os.path.join(args.out, "packing.md.tmp"), os.path.join(args.out, "packing.md"))
    with open(os.path.join(args.out, "packing_stages.json.tmp"), "w") as f:
        json.dump([{k: v for k, v in r.items()} for r in res], f, indent=1)
    os.replace(os.path.join(args.out, "packing_stages.json.tmp"), os.path.join(args.out, "packing_stages.json"))
    print("\n".join(md))
    try:
        plot(os.path.join(args.out, "packing.png"), res, args.shear_csv or os.path.join(args.out, "shear_flow.csv"))
    except ImportError:
        pass
    return 1 if any(r["error"] for r in res) else 0


if __name__ == "__main__":
    sys.exit(main())
