#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Bulk friction of sheared rods (docs/shear.md): dense Lees-Edwards shear at constant pressure of
bumpy, superposed and spherocylinder rods of the same length and diameter, in 3D, with `rodem run`.

For each model, particle friction and inertial number I the scene is written (a log pile of rods in
a periodic box, compressed to the pressure by the box-height control while sheared), run, and its
stress.csv and bodies.csv reduced over the steady part (strain >= the transient): mu = -s_xz / p,
phi, the nematic order S (largest eigenvalue of <(3 u u - 1) / 2>) and the angle of the director to
the flow in the flow-gradient plane, each with the standard error of 5 block means. The friction
error in flow is mu(model) / mu(spherocylinder) - 1 at the same I and particle friction; the
single-rod tilt and drag errors of results/friction_bumpiness.csv (3D) are put beside it.

  verification/shear/shear_study.py --preset short --out results     # main job (~2 min)
  verification/shear/shear_study.py --preset inertial --out results/shear_inertial \
      --friction-csv results/friction_bumpiness.csv                   # mu(I) from I = 0.003 to 0.1 (~1 h)
  verification/shear/shear_study.py --preset models --out results/shear_models \
      --friction-csv results/friction_bumpiness.csv                   # every alpha, mu_p 0.5 and 0.1 (~45 min)
  verification/shear/shear_study.py --preset friction --out results/shear_friction \
      --friction-csv results/friction_mu0.1/friction_bumpiness.csv    # mu_p 0.1 at I = 0.1 and 0.01 (~20 min)
  verification/shear/shear_study.py --preset slow --out results/shear_slow \
      --start-dir results/shear_inertial --friction-csv results/friction_bumpiness.csv
                                     # I = 0.001, continuing the inertial preset's I = 0.003 runs (~1.3 h)
  verification/shear/shear_study.py --preset models_slow --out results/shear_models_slow \
      --friction-csv results/friction_bumpiness.csv results/friction_mu0.1/friction_bumpiness.csv
                                     # every alpha at I = 0.01, continuing the models preset's I = 0.1 runs
  verification/shear/shear_study.py --preset friction_slow --out results/shear_friction_slow \
      --start-dir results/shear_friction --friction-csv results/friction_mu0.1/friction_bumpiness.csv
                                     # mu_p 0.1 at I = 0.003, continuing the friction preset's I = 0.01 runs
  verification/shear/shear_study.py --preset full --out results      # the whole study (days of CPU)
Writes OUT/shear_flow.csv, OUT/shear_flow.md, OUT/shear_flow.png and OUT/shear_runs/<case>/.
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

PRESETS = {
    # length_d: tip-to-tip length / d; layers etc. follow from min_rods.
    "short": dict(length_d=4, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.1],
                  mu=[0.5], min_rods=100, strain=20.0, transient=10.0),
    "inertial": dict(length_d=4, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.1, 0.03, 0.01, 0.003],
                     mu=[0.5], min_rods=100, strain=20.0, transient=10.0),
    "models": dict(length_d=4, models=["bumpy", "superposed:0.25", "superposed:0.5", "superposed:0.75",
                                       "superposed:0.9", "spherocylinder"],
                   inertial=[0.1], mu=[0.5, 0.1], min_rods=100, strain=20.0, transient=10.0),
    "friction": dict(length_d=4, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.1, 0.01],
                     mu=[0.1], min_rods=100, strain=20.0, transient=10.0),
    "medium": dict(length_d=5, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.1, 0.03],
                   mu=[0.5], min_rods=300, strain=20.0, transient=10.0),
    "full": dict(length_d=5, models=["bumpy", "superposed:0.25", "superposed:0.5", "superposed:0.75",
                                     "superposed:0.9", "spherocylinder"],
                 inertial=[0.1, 0.03, 0.01, 0.001], mu=[0.5, 0.1], min_rods=500, strain=30.0, transient=12.0),
    # I = 0.001 continued from the steady flow of the inertial preset's I = 0.003 runs (--start-dir):
    # the log pile would spend a strain of 10 dilating, at three times the steps per strain.
    "slow": dict(length_d=4, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.001],
                 mu=[0.5], min_rods=100, strain=10.0, transient=4.0, start_from=0.003,
                 start_dir="results/shear_inertial"),
    # Every alpha at I = 0.01 and mu_p 0.5 and 0.1, continued from the models preset's runs at I = 0.1.
    "models_slow": dict(length_d=4, models=["bumpy", "superposed:0.25", "superposed:0.5", "superposed:0.75",
                                            "superposed:0.9", "spherocylinder"],
                        inertial=[0.01], mu=[0.5, 0.1], min_rods=100, strain=10.0, transient=4.0, start_from=0.1,
                        start_dir="results/shear_models"),
    # mu_p = 0.1 at I = 0.003, continued from the friction preset's runs at I = 0.01 (--start-dir).
    "friction_slow": dict(length_d=4, models=["bumpy", "superposed:0.5", "spherocylinder"], inertial=[0.003],
                          mu=[0.1], min_rods=100, strain=10.0, transient=4.0, start_from=0.01,
                          start_dir="results/shear_friction"),
}
# The log pile starts ordered and denser than the flow: under shear it dilates for a strain of
# about 10 before mu and phi level off (rods of 4 d at I = 0.1), so the averages start there.

D = 1e-3          # rod diameter [m]
RHO = 1000.0      # density [kg/m^3]
PRESSURE = 100.0  # [Pa]; stiffness k = 1000 p d: overlaps about 1e-3 d
STIFFNESS = 1000.0 * PRESSURE * D


def geometry(model, length_d):
    """spheres, spacing, core length, actual alpha for a rod of tip-to-tip length length_d * d."""
    core = (length_d - 1.0) * D
    if model == "spherocylinder":
        return dict(kind="spherocylinder", spheres=1, spacing=D, length=core, alpha=1.0)
    if model == "bumpy":
        n = int(round(core / D)) + 1
        return dict(kind="bumpy", spheres=n, spacing=D, length=0.0, alpha=0.0)
    alpha = float(model.split(":")[1])
    intervals = max(1, round(core / (D * (1.0 - alpha))))
    s = core / intervals
    return dict(kind="superposed", spheres=intervals + 1, spacing=s, length=0.0, alpha=1.0 - s / D)


def scene(model, length_d, inertial, mu, min_rods, strain, seed=1, even=True, control_ti=0.0):
    """The scene's TOML text, the rod geometry, gamma_dot [1/s] and the number of rods. even: an
    even number of layers (False: the count as computed, for the test that shows why). control_ti:
    the box-height control's time in inertial times t_i = d sqrt(rho / p) (0: half a strain unit)."""
    g = geometry(model, length_d)
    tip = length_d * D
    # Three rods along each horizontal side: the box just above the smallest periodic length the
    # scene check allows a spherocylinder, 3 neighbour cells of (tip + skin), skin = 0.2 d (the
    # same box for every model); at least 1.4 times that high, as the pressure control
    # compresses the pile by up to a quarter.
    l_min = 3.0 * (tip + 0.2 * D) * 1.01
    n_along = 3
    along = l_min / n_along
    pitch = 1.1 * D
    side = n_along * along
    n_across = int(side / pitch)
    per_layer = n_along * n_across
    layers = max(math.ceil(min_rods / per_layer), math.ceil(1.4 * l_min / pitch))
    # An even number of layers, so that the layers cross across the sheared faces as everywhere
    # else: with an odd number the top layer lies along x like the bottom one, right above it in
    # the next box, and the shear drags its rods lengthwise over the bottom rods' bumps while the
    # pressure control holds the pile down: that contact deepens by the bumps' slope times the
    # sliding (about 1e-3 d per step at I = 0.03) until the overlap guard stops the run.
    if even:
        layers += layers % 2
    height = layers * pitch
    t_i = D * math.sqrt(RHO / PRESSURE)
    gamma = inertial / t_i
    # The box-height control relaxes over half a strain unit (5 t_i at I = 0.1), slower than the
    # flow rearranges at every I (with the even pile a control of 5 t_i also runs at I = 0.03).
    duration = strain / gamma
    rng = np.random.default_rng(seed)
    lines = [
        "[simulation]", "dimension = 3", f"duration = {duration:.9g}", "steps_per_contact = 25",
        "periodic = [true, true, true]", "box_min = [0.0, 0.0, 0.0]",
        f"box_max = [{side:.9g}, {side:.9g}, {height:.9g}]", f"shear_rate = {gamma:.9g}", f"pressure = {PRESSURE:.9g}",
        f"pressure_time = {control_ti * t_i if control_ti > 0.0 else 0.5 / gamma:.9g}", "",
        "[[material]]", 'name = "rod"', f"density = {RHO}", f"stiffness = {STIFFNESS:.9g}", "restitution = 0.5",
        f"friction = {mu}", "",
    ]
    for layer in range(layers):
        along_x = layer % 2 == 0
        for a in range(n_along):
            for b in range(n_across):
                u = (a + 0.5) * along
                v = (b + 0.5) * pitch
                x, y = (u, v) if along_x else (v, u)
                z = (layer + 0.5) * pitch
                tilt = rng.uniform(-0.02, 0.02, 3)
                axis = [1.0, tilt[1], tilt[2]] if along_x else [tilt[0], 1.0, tilt[2]]
                lines += ["[[rod]]", 'material = "rod"', f'model = "{g["kind"]}"', f"diameter = {D}",
                          f"position = [{x:.9g}, {y:.9g}, {z:.9g}]", f"axis = [{axis[0]:.6g}, {axis[1]:.6g}, {axis[2]:.6g}]"]
                if g["kind"] == "spherocylinder":
                    lines.append(f"length = {g['length']:.9g}")
                else:
                    lines += [f"spheres = {g['spheres']}", f"spacing = {g['spacing']:.9g}"]
                lines.append("")
    return "\n".join(lines), g, gamma, layers * per_layer


def last_state(path, side):
    """The last rows of a sheared run's bodies.csv (one per rod), the box height and the image
    offset at that time: from the unwrapped centres, zu - z = c H and, for a rod that crossed the
    sheared faces once (c = +-1), c (xu - x) = the offset (mod L_x)."""
    with open(path) as f:
        rows = [dict((k, float(v)) for k, v in r.items()) for r in csv.DictReader(f)]
    t_end = max(r["t"] for r in rows)
    rows = [r for r in rows if r["t"] == t_end]
    guess = max(r["z"] for r in rows)
    counts = [round((r["zu"] - r["z"]) / guess) for r in rows]
    heights = [(r["zu"] - r["z"]) / c for r, c in zip(rows, counts) if c]
    offsets = [math.remainder(c * (r["xu"] - r["x"]), side) for r, c in zip(rows, counts) if abs(c) == 1]
    if not heights or not offsets:
        raise RuntimeError(f"{path}: no rod crossed the sheared faces, so the box and offset are unknown")
    height, offset = float(np.median(heights)), offsets[0]
    if max(abs(h - height) for h in heights) > 1e-9 * height or max(
            abs(math.remainder(o - offset, side)) for o in offsets) > 1e-9 * side:
        raise RuntimeError(f"{path}: the unwrapped centres disagree on the box height or the offset")
    return rows, t_end, height, offset


def end_state(out, side):
    """The rods, box height and image offset a sheared run in `out` ended with: final_state.csv
    and summary.json's box and offset, or (a summary without them) the last rows of bodies.csv."""
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    if "shear_offset" not in summary:
        rows, _, height, offset = last_state(os.path.join(out, "bodies.csv"), side)
        return rows, height, offset
    with open(os.path.join(out, "final_state.csv")) as f:
        rows = [dict((k, float(v)) for k, v in r.items()) for r in csv.DictReader(f)]
    return rows, summary["box_max"][2] - summary["box_min"][2], summary["shear_offset"]


def continued_scene(start_dir, model, start_inertial, inertial, mu, strain, name=None):
    """scene()'s tuple for a run that continues the state a run at start_inertial ended in: its
    box, image offset, rods (velocities and spins scaled by the ratio of the shear rates: the
    outputs' lab-frame velocities, which a scene takes as they are, then hold the new profile plus
    the old fluctuations scaled alike), at the new shear rate. The contact histories start afresh."""
    import tomllib
    name = name or f"{model.replace(':', '_')}_I{start_inertial:g}_mu{mu:g}"
    with open(os.path.join(start_dir, "shear_runs", name, "scene.toml"), "rb") as f:
        start = tomllib.load(f)
    side_x, side_y = start["simulation"]["box_max"][0], start["simulation"]["box_max"][1]
    rows, height, offset = end_state(os.path.join(start_dir, "shear_runs", name, "out"), side_x)
    gamma_start = start["simulation"]["shear_rate"]
    t_i = D * math.sqrt(RHO / PRESSURE)
    gamma = inertial / t_i
    ratio = gamma / gamma_start
    lines = [
        "[simulation]", "dimension = 3", f"duration = {strain / gamma:.9g}", "steps_per_contact = 25",
        "start_overlap = 0.05",  # (the flow's deepest contacts: about 0.02 d at this stiffness)
        "periodic = [true, true, true]", "box_min = [0.0, 0.0, 0.0]",
        f"box_max = [{side_x!r}, {side_y!r}, {height!r}]", f"shear_rate = {gamma:.9g}",
        f"shear_offset = {offset!r}", f"pressure = {PRESSURE:.9g}", f"pressure_time = {0.5 / gamma:.9g}", "",
        "[[material]]", 'name = "rod"', f"density = {RHO}", f"stiffness = {STIFFNESS:.9g}", "restitution = 0.5",
        f"friction = {mu}", "",
    ]
    shape = {k: v for k, v in start["rod"][0].items() if k in ("model", "diameter", "length", "spheres", "spacing")}
    shape_lines = [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in shape.items()]
    for r in rows:
        lines += ["[[rod]]", 'material = "rod"', *shape_lines,
                  f"position = [{r['x']!r}, {r['y']!r}, {r['z']!r}]", f"axis = [{r['ax']!r}, {r['ay']!r}, {r['az']!r}]",
                  f"velocity = [{r['vx'] * ratio!r}, {r['vy'] * ratio!r}, {r['vz'] * ratio!r}]",
                  f"angular_velocity = [{r['wx'] * ratio!r}, {r['wy'] * ratio!r}, {r['wz'] * ratio!r}]", ""]
    return "\n".join(lines), gamma, len(rows)


def block_mean(values, blocks=5):
    v = np.asarray(values, dtype=float)
    if len(v) < blocks:
        return float(np.mean(v)) if len(v) else float("nan"), float("nan")
    means = [np.mean(b) for b in np.array_split(v, blocks)]
    return float(np.mean(means)), float(np.std(means, ddof=1) / math.sqrt(blocks))


def drift(values):
    """Mean of the second half minus the mean of the first half (a steady part shows ~0)."""
    v = np.asarray(values, dtype=float)
    h = len(v) // 2
    return float(np.mean(v[h:]) - np.mean(v[:h])) if h else float("nan")


def orientation(rows):
    """Nematic order S (largest eigenvalue of Q = <(3 u u - 1) / 2>) and the mean orientation angle
    to the flow in the flow-gradient (x-z) plane [deg]: the angle of the principal axis of Q's x-z
    block, 0.5 atan2(2 Q_xz, Q_xx - Q_zz), positive toward the extension axis of u_x = gamma_dot z."""
    u = np.array([[r["ax"], r["ay"], r["az"]] for r in rows], dtype=float)
    q = (3.0 * np.einsum("ni,nj->ij", u, u) / len(u) - np.eye(3)) / 2.0
    w = np.linalg.eigvalsh(q)
    return float(w[-1]), math.degrees(0.5 * math.atan2(2.0 * q[0, 2], q[0, 0] - q[2, 2]))


def run_case(args, preset, model, inertial, mu):
    name = f"{model.replace(':', '_')}_I{inertial:g}_mu{mu:g}"
    case_dir = os.path.join(args.out, "shear_runs", name)
    os.makedirs(case_dir, exist_ok=True)
    if preset.get("start_from"):
        g = geometry(model, preset["length_d"])
        try:
            text, gamma, n_rods = continued_scene(args.start_dir, model, preset["start_from"], inertial, mu,
                                                  preset["strain"])
        except (OSError, RuntimeError, KeyError) as e:
            return dict(model=model, inertial=inertial, mu_p=mu, error=f"start state: {e}"[-300:])
    else:
        text, g, gamma, n_rods = scene(model, preset["length_d"], inertial, mu, preset["min_rods"], preset["strain"])
    # stress.csv: 400 rows over the run; bodies.csv (orientations): 40
    path = os.path.join(case_dir, "scene.toml")
    with open(path, "w") as f:
        f.write(text)
    check = subprocess.run([args.rodem, "check", path], capture_output=True, text=True)
    steps = None
    for line in check.stdout.splitlines():  # "  N steps to t = ... s"
        words = line.split()
        if len(words) > 1 and words[1] == "steps" and words[0].isdigit():
            steps = int(words[0])
    if check.returncode != 0 or steps is None:
        message = (check.stderr or check.stdout).strip() or f"rodem check: exit code {check.returncode}"
        return dict(model=model, inertial=inertial, mu_p=mu, error=message[-300:])
    stress_every = max(1, steps // 400)
    every = max(1, steps // 40)
    cmd = [args.rodem, "run", path, "--out", os.path.join(case_dir, "out"), "--overwrite", "--quiet", "--force",
           "--threads", str(args.threads), "--set", f"output.stress_every={stress_every}", "--set", f"output.every={every}"]
    out = os.path.join(case_dir, "out")
    if not (args.reuse and os.path.exists(os.path.join(out, "summary.json"))):
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            message = (r.stderr or r.stdout).strip() or f"rodem run: exit code {r.returncode}"  # (a signal: none)
            return dict(model=model, inertial=inertial, mu_p=mu, error=message[-300:])
    with open(os.path.join(out, "stress.csv")) as f:
        st = list(csv.DictReader(f))
    t_steady = preset["transient"] / gamma
    steady = [s for s in st if float(s["t"]) >= t_steady]
    mu_m, mu_e = block_mean([float(s["mu"]) for s in steady])
    phi_m, phi_e = block_mean([float(s["packing_fraction"]) for s in steady])
    mu_d, phi_d = drift([float(s["mu"]) for s in steady]), drift([float(s["packing_fraction"]) for s in steady])
    history = ([float(s["t"]) * gamma for s in st], [float(s["mu"]) for s in st],
               [float(s["packing_fraction"]) for s in st])
    i_m, _ = block_mean([float(s["I"]) for s in steady])
    p_m, _ = block_mean([float(s["pressure"]) for s in steady])
    # The normal stress on the shear planes, s_zz, is not the mean pressure: mu against it (what a
    # shear cell driven by walls imposes) and the normal stress differences, over the pressure.
    mu_zz, mu_zz_e = block_mean([float(s["mu"]) * float(s["pressure"]) / float(s["szz"]) for s in steady])
    n1, _ = block_mean([(float(s["sxx"]) - float(s["szz"])) / float(s["pressure"]) for s in steady])
    n2, _ = block_mean([(float(s["szz"]) - float(s["syy"])) / float(s["pressure"]) for s in steady])
    with open(os.path.join(out, "bodies.csv")) as f:
        rows = [dict((k, float(v)) for k, v in r_.items()) for r_ in csv.DictReader(f)]
    times = sorted({r_["t"] for r_ in rows if r_["t"] >= t_steady})
    s_list, a_list = [], []
    for t in times:
        s_, a_ = orientation([r_ for r_ in rows if r_["t"] == t])
        s_list.append(s_)
        a_list.append(a_)
    s_m, s_e = block_mean(s_list)
    a_m, a_e = block_mean(a_list)
    return dict(model=model, alpha=g["alpha"], spheres=g["spheres"], rods=n_rods, inertial=inertial, mu_p=mu,
                I_measured=i_m, pressure=p_m, mu=mu_m, mu_err=mu_e, mu_zz=mu_zz, mu_zz_err=mu_zz_e, n1=n1, n2=n2,
                phi=phi_m, phi_err=phi_e, S=s_m, S_err=s_e,
                angle_deg=a_m, angle_err=a_e, mu_drift=mu_d, phi_drift=phi_d, S_drift=drift(s_list),
                steady_rows=len(steady), history=history, error="")


def single_rod_errors(path):
    """(test, alpha-model key, mu) -> friction error, from friction_bumpiness.csv (3D)."""
    out = {}
    if not os.path.exists(path):
        return out
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["dim"] != "3":
                continue
            out[(r["test"], r["model"], round(float(r["alpha"]), 2), float(r["mu"]))] = float(r["friction_error"])
    return out


def plot(path, preset, res):
    """Three panels: mu against I (a preset of several I, at its first mu_p) or against alpha (one
    I, per mu_p); the friction errors in flow and of the single rod against alpha, per mu_p; mu
    and phi against strain per run (the approach to the steady part)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ok = [r for r in res if not r["error"]]
    by_alpha = lambda rows: sorted(rows, key=lambda r: r["alpha"])
    if len(preset["inertial"]) > 1:
        for m in preset["models"]:
            pts = [r for r in ok if r["model"] == m and r["mu_p"] == preset["mu"][0]]
            if pts:
                ax[0].errorbar([r["I_measured"] for r in pts], [r["mu"] for r in pts], yerr=[r["mu_err"] for r in pts],
                               marker="o", label=m, capsize=3)
        ax[0].set_xscale("log"), ax[0].set_xlabel("I"), ax[0].set_title(f"mu(I), mu_p = {preset['mu'][0]}")
    else:
        for mu in preset["mu"]:
            pts = by_alpha([r for r in ok if r["mu_p"] == mu])
            ax[0].errorbar([r["alpha"] for r in pts], [r["mu"] for r in pts], yerr=[r["mu_err"] for r in pts],
                           marker="o", label=f"mu_p = {mu:g}", capsize=3)
        ax[0].set_xlabel("alpha (0 = bumpy, 1 = spherocylinder)"), ax[0].set_title(f"mu at I = {preset['inertial'][0]:g}")
    ax[0].set_ylabel("mu = tau / p"), ax[0].legend(fontsize=8)
    for mu, colour in zip(preset["mu"], ["tab:blue", "tab:red", "tab:green"]):
        pts = by_alpha([r for r in ok if r["model"] != "spherocylinder" and r["mu_p"] == mu])
        several = len(preset["inertial"]) > 1  # (then one flow point per I at each alpha, unjoined)
        for key, lab, mk, ls in (("flow_error", "flow (this study)", "o", "none" if several else "-"),
                                 ("drag_error", "single rod: drag", "^", ":"),
                                 ("tilt_error", "single rod: tilt", "s", "--")):
            xy = [(r["alpha"], 100 * r[key]) for r in pts if np.isfinite(r[key])]
            if xy:
                ax[1].plot(*zip(*xy), marker=mk, ls=ls, color=colour, lw=1, label=f"{lab}, mu_p = {mu:g}")
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set_yscale("symlog", linthresh=10)  # the flow errors (a few %) beside the tilt errors (hundreds)
    ax[1].set_xlabel("alpha (0 = bumpy)"), ax[1].set_ylabel("friction error vs spherocylinder [%]")
    ax[1].legend(fontsize=7)
    twin = ax[2].twinx()
    for r in ok:
        strain, mu_t, phi_t = (np.asarray(h) for h in r["history"])
        k = max(1, len(strain) // 100)  # running means over about a hundredth of the run
        smooth = lambda v: np.convolve(v, np.ones(k) / k, mode="valid")
        line, = ax[2].plot(smooth(strain), smooth(mu_t), lw=1,
                           label=f"{r['model']}, I = {r['inertial']:g}, mu_p = {r['mu_p']:g}")
        twin.plot(smooth(strain), smooth(phi_t), lw=1, ls="--", color=line.get_color())
    ax[2].axvline(preset["transient"], color="k", lw=0.5)
    ax[2].set_xlabel("strain"), ax[2].set_ylabel("mu (solid)"), twin.set_ylabel("phi (dashed)")
    ax[2].set_title("approach to the steady part (right of the line)"), ax[2].legend(fontsize=5, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def markdown(args, preset, res):
    """The result table's lines, with the preset and command it came from."""
    fmt = lambda v, e, d=3: "n/a" if not np.isfinite(v) else (f"{v:.{d}f} ± {e:.{d}f}" if np.isfinite(e) else f"{v:.{d}f}")
    pct = lambda v: "n/a" if not np.isfinite(v) else f"{100 * v:+.1f} %"
    flow_cell = lambda r: ("(reference)" if r["model"] == "spherocylinder"
                           else f"{pct(r['flow_error'])} ± {100 * r['flow_error_err']:.1f}")
    md = [f"Preset `{args.preset}`: rods of {preset['length_d']} d tip to tip, p = {PRESSURE:g} Pa, "
          f"k_n = {STIFFNESS:g} N/m (k_n / (p d) = 1000), e = 0.5, strain {preset['strain']:g}, steady from strain "
          f"{preset['transient']:g}; ± = standard error of 5 block means; drift = the steady part's second half "
          f"minus its first half (mu, phi, S); mu_zz = tau / s_zz, the shear stress over the normal stress on "
          f"the shear planes, and its error against the spherocylinder's; N1 = s_xx - s_zz, N2 = s_zz - s_yy. "
          + (f"Each run continues the end state of the same model's run at I = {preset['start_from']:g} "
             f"(`--start-dir {args.start_dir}`), the strain counted from there. " if preset.get("start_from") else "")
          + f"`verification/shear/shear_study.py --preset {args.preset}"
          f"{' --inertial ' + ' '.join(f'{i:g}' for i in preset['inertial']) if args.inertial else ''}"
          f"{' --models ' + ' '.join(preset['models']) if args.models else ''}`.", "",
          "| model | alpha | rods | mu_p | I (nominal / measured) | mu = tau/p | phi | S | angle to flow | drift of mu, phi, S | friction error in flow | mu_zz (its error) | N1/p, N2/p | single-rod tilt error | single-rod drag error |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res:
        if r["error"]:
            md.append(f"| {r['model']} | | | {r['mu_p']} | {r['inertial']:g} | failed: {r['error'][:80]} | | | | | | | | | |")
            continue
        md.append(f"| {r['model']} | {r['alpha']:.2f} | {r['rods']} | {r['mu_p']} | {r['inertial']:g} / {r['I_measured']:.3g} | "
                  f"{fmt(r['mu'], r['mu_err'])} | {fmt(r['phi'], r['phi_err'])} | {fmt(r['S'], r['S_err'], 3)} | "
                  f"{fmt(r['angle_deg'], r['angle_err'], 1)}° | "
                  f"{r['mu_drift']:+.3f}, {r['phi_drift']:+.3f}, {r['S_drift']:+.3f} | "
                  f"{flow_cell(r)} | "
                  f"{r['mu_zz']:.3f} ({'reference' if r['model'] == 'spherocylinder' else pct(r['flow_error_zz'])}) | "
                  f"{r['n1']:+.2f}, {r['n2']:+.2f} | "
                  f"{pct(r['tilt_error'])} | {pct(r['drag_error'])} |")
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", choices=sorted(PRESETS), default="short")
    ap.add_argument("--out", default="results")
    ap.add_argument("--rodem", default=os.path.join(ROOT, "build", "rodem"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reuse", action="store_true", help="keep the runs that finished (OUT/shear_runs/*/out/summary.json)")
    ap.add_argument("--inertial", type=float, nargs="*", help="only these inertial numbers of the preset")
    ap.add_argument("--models", nargs="*", help="only these models of the preset (e.g. bumpy superposed:0.5)")
    ap.add_argument("--start-dir", default=None,
                    help="a preset that continues earlier runs (slow, models_slow, friction_slow) takes their "
                         "states from START_DIR/shear_runs (default: the earlier preset's usual --out)")
    ap.add_argument("--friction-csv", nargs="+", default=None,
                    help="single-rod errors, one or more friction_bumpiness.csv (default OUT/friction_bumpiness.csv)")
    args = ap.parse_args()
    preset = dict(PRESETS[args.preset])
    args.start_dir = args.start_dir or preset.get("start_dir", "")
    if args.inertial:
        preset["inertial"] = [i for i in preset["inertial"] if any(abs(i - j) < 1e-12 for j in args.inertial)]
    if args.models:
        preset["models"] = [m for m in preset["models"] if m in args.models]
    cases = [(m, i, mu) for mu in preset["mu"] for i in preset["inertial"] for m in preset["models"]]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        res = list(pool.map(lambda c: run_case(args, preset, *c), cases))
    ref = {(r["inertial"], r["mu_p"]): r for r in res if r["model"] == "spherocylinder" and not r["error"]}
    for r in res:
        c = ref.get((r["inertial"], r["mu_p"]))
        r["flow_error"] = r["mu"] / c["mu"] - 1.0 if c and not r["error"] else float("nan")
        r["flow_error_err"] = (abs(r["mu"] / c["mu"]) * math.hypot(r["mu_err"] / r["mu"], c["mu_err"] / c["mu"])
                               if c and not r["error"] and r["model"] != "spherocylinder" else 0.0)
        r["flow_error_zz"] = r["mu_zz"] / c["mu_zz"] - 1.0 if c and not r["error"] else float("nan")
    single = {}
    for path in args.friction_csv or [os.path.join(args.out, "friction_bumpiness.csv")]:
        single.update(single_rod_errors(path))

    def single_err(test, r):
        if r["error"]:
            return float("nan")
        kind = "capsule" if r["model"] == "spherocylinder" else ("bumpy" if r["model"] == "bumpy" else "superposed")
        for (t, m, a, mu), v in single.items():
            if t == test and mu == r["mu_p"] and (m == kind or (kind == "superposed" and m == "superposed")) and (
                    kind != "superposed" or abs(a - round(r["alpha"], 2)) < 0.06):
                return v
        return float("nan")

    cols = ["model", "alpha", "spheres", "rods", "inertial", "mu_p", "I_measured", "pressure", "mu", "mu_err", "phi",
            "phi_err", "S", "S_err", "angle_deg", "angle_err", "mu_drift", "phi_drift", "S_drift", "flow_error",
            "flow_error_err", "mu_zz", "mu_zz_err", "flow_error_zz", "n1", "n2", "tilt_error", "drag_error",
            "steady_rows", "error"]
    for r in res:
        r["tilt_error"] = single_err("tilt", r)
        r["drag_error"] = single_err("drag", r)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "shear_flow.csv.tmp"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in res:
            w.writerow(r)
    os.replace(os.path.join(args.out, "shear_flow.csv.tmp"), os.path.join(args.out, "shear_flow.csv"))
    md = markdown(args, preset, res)
    with open(os.path.join(args.out, "shear_flow.md.tmp"), "w") as f:
        f.write("\n".join(md) + "\n")
    os.replace(os.path.join(args.out, "shear_flow.md.tmp"), os.path.join(args.out, "shear_flow.md"))
    print("\n".join(md))
    try:
        plot(os.path.join(args.out, "shear_flow.png"), preset, res)
    except ImportError:
        pass
    return 1 if any(r["error"] for r in res) else 0


if __name__ == "__main__":
    sys.exit(main())
