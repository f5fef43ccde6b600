#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Beverloo study (verification/hopper/BEVERLOO.md): the steady discharge rate W of a flat-bottomed silo
against its outlet width D, in 2D and 3D, fitted by W = C (D - k d_eq)^n with GSL
(rodem_beverloo_fit), with a steadiness check and bumpy vs superposed rods of the same shape.

Design (the first try, with the 400-rod funnel of data/hopper_2d.toml, had no steady regime):
- scenes data/beverloo_{2,3}d.toml: a tall bin with a flat floor, filled by "layering" (one
  source per layer, each pouring into a box just above the pile left by the one before, so no rod
  falls more than ~4 cm and impacts stay slow), with the rods and materials of data/hopper_{2,3}d;
- one fill per rod model and seed, run with the floor closed (the two floor walls meet) and a
  checkpoint at its end; every outlet width restarts from that checkpoint with the floor walls
  shortened to leave an outlet of width D (the same packing for all D; the floor of the fill is a
  superset of every later floor, so the restored wall neighbour lists stay valid);
- a discharge run is stopped (killed) once STOP_FRAC of the rods are out, or declared jammed
  when no rod leaves for JAM_S seconds of simulated time; jammed runs are excluded from the fit;
- W is the slope of discharged mass vs time while the discharged count goes from LO to HI of
  the rods in the bin at opening; steadiness compares the slopes of the window's two halves; the
  standard error of W comes from the scatter of the slopes of 5 equal blocks of the window.
- d_eq is the rod's equivalent diameter: the disk of the same area (2D), the sphere of the same
  volume (3D), with the exact union area/volume (docs/model.md).

    python3 verification/hopper/beverloo.py --rodem build/rodem --fit build/rodem_beverloo_fit \\
        --out results/beverloo [--dims 2 3] [--jobs 2] [--seeds 3] [--seeds3 1] [--fresh]
    python3 verification/hopper/beverloo.py --write-scenes     # regenerate data/beverloo_*.toml

Finished runs (RUNDIR/run.json) are reused unless --fresh, so an interrupted study continues.
"""
import argparse
import concurrent.futures as cf
import csv
import glob
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

# ---------------------------------------------------------------------------------------------
# Geometry and schedule. Change these, then `--write-scenes` (the scenes are generated from them).
ROD = {  # the rods of data/hopper_{2,3}d.toml
    2: dict(diameter=1.0e-3, spheres=11, spacing=0.5e-3),
    3: dict(diameter=1.5e-3, spheres=6, spacing=0.75e-3),
}
BUMPY = {2: dict(spheres=6, spacing=1.0e-3)}  # same d and tip-to-tip length (6 mm) as ROD[2]
# 3D has no bumpy rod of ROD[3]'s length: (N - 1) d + d = 5.25 mm needs N = 3.5.
MATERIAL = {2: 1.0e3, 3: 2.0e3}  # linear stiffness [N/m], as in data/hopper_{2,3}d.toml
HALF_WIDTH = {2: 0.060, 3: 0.032}  # bin half-width [m] (3D: square bin)
WALL_TOP = {2: 0.26, 3: 0.10}
LAYERS = {2: 14, 3: 8}
PER_LAYER = {2: 168, 3: 1900}
LAYER_PITCH = {2: 0.011, 3: 0.0075}  # [m] the settled thickness of one layer (roughly)
LAYER_BOX = {2: 0.024, 3: 0.025}  # [m] height of a layer's insertion box
LAYER_MARGIN = {2: 0.004, 3: 0.0045}  # [m] box edge to the side walls
LAYER_DT = {2: 0.09, 3: 0.10}  # [s] between layers
LAYER_POUR = {2: 0.02, 3: 0.03}  # [s] each layer pours during this
T_FILL = {2: 1.6, 3: 1.1}  # [s] the fill ends (settled) and the outlet opens
T_MAX = {2: 7.0, 3: 4.0}  # [s] longest discharge (a run normally stops at STOP_FRAC)
# 3D: 15-25 mm (D/l = 2.9-4.8; B / D_max = 2.56); 12.5 mm flowed at ~400 rods/s in the 32 mm bin, too slow here
WIDTHS = {2: [0.030, 0.035, 0.038, 0.041, 0.048, 0.056], 3: [0.015, 0.0175, 0.020, 0.0225, 0.025]}
BUMPY_WIDTHS = {2: [0.035, 0.048, 0.056]}
SEED1_ONLY = {2: [0.030]}  # jammed after 228 rods with seed 1: not repeated for more seeds
D_FILL_3D = 0.026  # [m] the fill's front/back floor plates span this (>= every 3D width)
DEMO_WIDTH = {2: 0.041, 3: 0.015}
# dt = t_c / steps. 2D: 20, as data/hopper_2d.toml; with 10 the dense 2D packings of 11-sphere
# rods went numerically unstable (rods spun up to ~1000 rad/s and tripped the speed or overlap
# guard; docs/design.md, compound contacts and the time step). 3D: 10 (half of data/hopper_3d.toml's
# 20, for run time: results/runtime_cheapest.md finds 10 the cheapest setting for 1 % error);
# the 3D fills settled to a mean speed < 1e-5 m/s and no 3D run tripped a guard.
STEPS_PER_CONTACT = {2: 20, 3: 10}  # the outlet of the scene file run on its own
# Fit window (fractions of the rods in the bin at opening) and where a run stops. 3D is much
# shorter: with all ~15000 rods in the bin a step costs 15-22 ms of CPU (1-1.5 us per rod), i.e.
# 0.4-0.6 h of CPU per simulated second, so the window is ~750 rods (2 % to 7 % out; the first
# 2 %, ~300 rods, pass the start-up transient); the pile then falls by only ~5 % of its height and
# stays > 2 D_max high.
LO = {2: 0.20, 3: 0.02}
HI = {2: 0.70, 3: 0.07}
STOP_FRAC = {2: 0.72, 3: 0.075}
LOCAL_TOP = {2: 1.0, 3: 0.075}  # the steadiness plot's local rates: 10 bins of the discharged fraction up to this
JAM_S = 0.5  # [s] no rod out for this long: jammed
JAM_MARGIN = 10  # rods: a jammed run's window ends this many rods before the jam
MIN_SPAN = {2: 0.20, 3: 0.03}  # a jammed (or unfinished) run enters the fit if its window still spans this fraction
POLL_CKPT = 0.05  # [s] checkpoints (and so discharge.csv) of a discharge run, for polling
N_EXPECTED = {2: 1.5, 3: 2.5}
K_SENSITIVITY = [0, 1, 2, 3, 4]
N_PROFILE = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]
DENSITY = 2500.0
THICKNESS_2D = 1.0e-3


def scene_path(dim):
    return os.path.join("data", f"beverloo_{dim}d.toml")


# ---------------------------------------------------------------------------------------------
# Equivalent diameters (the exact union volume, docs/model.md; the 2D area likewise).
def rod_size(dim, spheres, spacing, diameter):
    r, s, n = diameter / 2, spacing, spheres
    if dim == 2:
        a = s / 2
        strip = 2 * (a * math.sqrt(r * r - a * a) + r * r * math.asin(a / r))  # |u| < s/2 of one disk
        area = (n - 1) * strip + math.pi * r * r
        return area, math.sqrt(4 * area / math.pi)
    vol = math.pi * ((n - 1) * (r * r * s - s ** 3 / 12) + 4 / 3 * r ** 3)
    return vol, (6 * vol / math.pi) ** (1 / 3)


def tip_length(rod):
    return (rod["spheres"] - 1) * rod["spacing"] + rod["diameter"]


# ---------------------------------------------------------------------------------------------
# Walls: 2D walls 0, 1 are the floor left and right of the outlet, 2, 3 the side walls, 4 a
# closing segment (used only when the scene runs on its own). 3D walls 0-3 are the floor plates
# around a square outlet, 4-7 the side walls, 8 the closing plate.
def floor_2d(D):
    b = HALF_WIDTH[2]
    return [[[-b, 0.0], [-D / 2, 0.0]], [[D / 2, 0.0], [b, 0.0]]]


def floor_3d(D, fill=False):
    b = HALF_WIDTH[3]
    if fill:  # closed: two halves, and front/back plates that contain every later one
        a, c = 0.0, D_FILL_3D / 2
        return [[(-b, -b, 0.0), (-a, -b, 0.0), (-a, b, 0.0), (-b, b, 0.0)],
                [(a, -b, 0.0), (b, -b, 0.0), (b, b, 0.0), (a, b, 0.0)],
                [(-c, -b, 0.0), (c, -b, 0.0), (c, 0.0, 0.0), (-c, 0.0, 0.0)],
                [(-c, 0.0, 0.0), (c, 0.0, 0.0), (c, b, 0.0), (-c, b, 0.0)]]
    a = D / 2
    return [[(-b, -b, 0.0), (-a, -b, 0.0), (-a, b, 0.0), (-b, b, 0.0)],
            [(a, -b, 0.0), (b, -b, 0.0), (b, b, 0.0), (a, b, 0.0)],
            [(-a, -b, 0.0), (a, -b, 0.0), (a, -a, 0.0), (-a, -a, 0.0)],
            [(-a, a, 0.0), (a, a, 0.0), (a, b, 0.0), (-a, b, 0.0)]]


def fmt_pts(pts):
    return "[" + ", ".join("[" + ", ".join("%.6g" % c for c in p) + "]" for p in pts) + "]"


def floor_sets(dim, D, fill=False):
    """--set overrides: the floor for outlet D (fill: closed) and no closing wall."""
    faces = floor_2d(0.0 if fill else D) if dim == 2 else floor_3d(D, fill)
    s = [f"wall.{i}.vertices={fmt_pts(f)}" for i, f in enumerate(faces)]
    s.append(f"wall.{4 if dim == 2 else 8}.remove_at=0")
    return s


def write_scene(dim):
    rod = ROD[dim]
    vol, deq = rod_size(dim, rod["spheres"], rod["spacing"], rod["diameter"])
    b, top, D = HALF_WIDTH[dim], WALL_TOP[dim], DEMO_WIDTH[dim]
    n = LAYERS[dim] * PER_LAYER[dim]
    unit = "mm^2" if dim == 2 else "mm^3"
    L = [f"# Beverloo silo in {dim}D (generated by verification/hopper/beverloo.py --write-scenes,",
         "# edit the constants there, not this file). A flat-bottomed bin "
         + (f"{2 * b * 1e3:.0f} mm wide" if dim == 2 else f"{2 * b * 1e3:.0f} x {2 * b * 1e3:.0f} mm"),
         f"# is filled by layering: {LAYERS[dim]} sources of {PER_LAYER[dim]} rods each, one every {LAYER_DT[dim]} s, each pouring",
         "# into a box just above the pile the one before left (falls of a few cm only). The rods and the",
         f"# material are those of data/hopper_{dim}d.toml (d = {rod['diameter'] * 1e3:g} mm, N = {rod['spheres']}, "
         f"s = {rod['spacing'] * 1e3:g} mm, tip-to-tip {tip_length(rod) * 1e3:g} mm,",
         ("# area " if dim == 2 else "# volume ") + f"{vol * (1e6 if dim == 2 else 1e9):.3f} {unit}, d_eq = {deq * 1e3:.3f} mm). "
         f"{n} rods; the outlet (width D = {D * 1e3:g} mm, centred on",
         f"# the origin) opens at T = {T_FILL[dim]} s when the closing wall is removed.",
         f"#   rodem run {scene_path(dim)}                 # the fill and a discharge through D = {D * 1e3:g} mm",
         "# The study (scripts/beverloo.sh) fills with a closed floor, then restarts the fill's last",
         "# checkpoint once per outlet width with the floor walls moved (--set wall.K.vertices=...).",
         "[simulation]", f"dimension = {dim}", f"duration = {T_FILL[dim] + (2.0 if dim == 2 else 1.0)}",
         "time_step = 0               # automatic: shortest contact time / steps_per_contact",
         f"steps_per_contact = {STEPS_PER_CONTACT[dim]}",
         "gravity = [0.0, -9.81]" if dim == 2 else "gravity = [0.0, 0.0, -9.81]"]
    if dim == 2:
        L.append(f"thickness = {THICKNESS_2D}")
    L += ["sink = -0.02                # m: rods whose centre falls 2 cm below the outlet are removed and counted", "",
          "[output]", f'directory = "out/beverloo_{dim}d"', "stats_every = 0.005", "vtk_every = 0.05",
          "checkpoint_every = 0", "outlet_height = -0.002", "",
          "[[material]]", 'name = "rod"', f"density = {DENSITY}", 'contact = "linear"', f"stiffness = {MATERIAL[dim]:.1f}",
          "restitution = 0.3", "friction = 0.5", 'damping_mass = "contact"', ""]
    m = b - LAYER_MARGIN[dim]
    for j in range(LAYERS[dim]):
        z0 = 0.003 + LAYER_PITCH[dim] * j if dim == 3 else 0.004 + LAYER_PITCH[dim] * j
        t0 = LAYER_DT[dim] * j
        lo = [-m, z0] if dim == 2 else [-m, -m, z0]
        hi = [m, z0 + LAYER_BOX[dim]] if dim == 2 else [m, m, z0 + LAYER_BOX[dim]]
        L += ["[[source]]", 'material = "rod"', 'model = "superposed"', f"diameter = {rod['diameter']}",
              f"spheres = {rod['spheres']}", f"spacing = {rod['spacing']}",
              f"rate = {PER_LAYER[dim] / LAYER_POUR[dim]:.6g}", f"start = {t0:.4f}", f"stop = {t0 + LAYER_POUR[dim]:.4f}",
              "region_min = [" + ", ".join("%.6g" % c for c in lo) + "]",
              "region_max = [" + ", ".join("%.6g" % c for c in hi) + "]",
              "velocity = [0.0, 0.0]" if dim == 2 else "velocity = [0.0, 0.0, 0.0]",
              f"seed = {1000 + j}", "max_angle = 90.0", ""]
    if dim == 2:
        walls = floor_2d(D) + [[[-b, 0.0], [-b, top]], [[b, 0.0], [b, top]]]
        close = [[-D / 2 - 0.002, 0.0], [D / 2 + 0.002, 0.0]]
    else:
        walls = floor_3d(D)
        for sx in (-1, 1):
            walls.append([(sx * b, -b, 0.0), (sx * b, b, 0.0), (sx * b, b, top), (sx * b, -b, top)])
        for sy in (-1, 1):
            walls.append([(-b, sy * b, 0.0), (b, sy * b, 0.0), (b, sy * b, top), (-b, sy * b, top)])
        c = D / 2 + 0.002
        close = [(-c, -c, 0.0), (c, -c, 0.0), (c, c, 0.0), (-c, c, 0.0)]
    kind = "segment" if dim == 2 else "polygon"
    names = (["floor left of the outlet", "floor right of the outlet", "left side wall", "right side wall"] if dim == 2
             else ["floor -x", "floor +x", "floor -y (between the x plates)", "floor +y", "side -x", "side +x",
                   "side -y", "side +y"])
    for w, nm in zip(walls, names):
        L += [f"# {nm}", "[[wall]]", f'type = "{kind}"', 'material = "rod"', f"vertices = {fmt_pts(w)}", ""]
    L += ["# the closing wall under the outlet, removed when the discharge starts", "[[wall]]", f'type = "{kind}"',
          'material = "rod"', f"vertices = {fmt_pts(close)}", f"remove_at = {T_FILL[dim]}", ""]
    with open(scene_path(dim), "w") as f:
        f.write("\n".join(L))
    print("wrote", scene_path(dim))


# ---------------------------------------------------------------------------------------------
# Runs.
LOCK = threading.Lock()


def log(msg):
    with LOCK:
        print(time.strftime("%H:%M:%S"), msg, flush=True)


def read_discharge(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        return [{k: float(v) for k, v in r.items()} for r in rows]
    except (OSError, ValueError):
        return []


def model_sets(dim, model, seed):
    s = []
    for j in range(LAYERS[dim]):
        s.append(f"source.{j}.seed={1000 * seed + j}")
        if model == "bumpy":
            s += [f'source.{j}.model="bumpy"', f"source.{j}.spheres={BUMPY[dim]['spheres']}",
                  f"source.{j}.spacing={BUMPY[dim]['spacing']}"]
    return s


def rodem_cmd(rodem, dim, out, sets, restart=None):
    cmd = ["nice", "-n", "19", rodem, "run", scene_path(dim), "--out", out, "--quiet", "--threads", "1"]
    if restart:
        cmd += ["--restart", restart]
    for s in sets:
        cmd += ["--set", s]
    return cmd


CHILDREN = set()


def start_rodem(cmd):
    p = subprocess.Popen(cmd, env=dict(os.environ, OMP_NUM_THREADS="1"))
    with LOCK:
        CHILDREN.add(p)
    return p


def reap(p, block=True):
    """Like Popen.wait/poll, and keeps the child's CPU time (user + system) in p.cpu_s."""
    if p.returncode is not None:
        return p.returncode
    pid, status, ru = os.wait4(p.pid, 0 if block else os.WNOHANG)
    if pid == 0:
        return None
    p.returncode = os.waitstatus_to_exitcode(status)
    p.cpu_s = ru.ru_utime + ru.ru_stime
    return p.returncode


def stop_children(*_):
    with LOCK:
        for p in CHILDREN:
            if p.poll() is None:
                p.terminate()
    sys.exit(1)


def finished(rundir):
    p = os.path.join(rundir, "run.json")
    if os.path.exists(p):
        with open(p) as f:
            return json.load(f)
    return None


def do_fill(a, dim, model, seed):
    rundir = os.path.join(a.out, f"{dim}d", f"{model}_s{seed}", "fill")
    done = finished(rundir)
    if done:
        return done
    if os.path.isdir(rundir):
        shutil.rmtree(rundir)
    sets = model_sets(dim, model, seed) + floor_sets(dim, 0.0, fill=True) + [
        f"simulation.duration={T_FILL[dim]}", f"output.checkpoint_every={T_FILL[dim]}", "output.vtk_every=0"]
    log(f"{dim}D {model} seed {seed}: fill ({LAYERS[dim] * PER_LAYER[dim]} rods, {T_FILL[dim]} s)")
    t0 = time.time()
    p = start_rodem(rodem_cmd(a.rodem, dim, rundir, sets))
    if reap(p) != 0:
        raise RuntimeError(f"rodem failed ({p.returncode}) in {rundir}")
    ck = sorted(glob.glob(os.path.join(rundir, "checkpoints", "t_*.ckpt")))
    with open(os.path.join(rundir, "summary.json")) as f:
        summ = json.load(f)
    masses = [bd["mass"] for bd in summ["bodies"] if not bd["fixed"]]
    info = dict(checkpoint=ck[-1], wall_s=time.time() - t0, cpu_s=getattr(p, "cpu_s", None), n_rods=len(masses), rod_mass=sum(masses) / len(masses),
                time_step=summ["time_step"], dropped=summ["dropped"])
    # Settledness and height of the pile at the opening.
    with open(os.path.join(rundir, "final_state.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    up = "y" if dim == 2 else "z"
    hs = sorted(float(r[up]) for r in rows)
    sp = [math.sqrt(sum(float(r[c]) ** 2 for c in ("vx", "vy", "vz"))) for r in rows]
    info.update(fill_height=hs[int(0.99 * (len(hs) - 1))], max_speed=max(sp), mean_speed=sum(sp) / len(sp))
    with open(os.path.join(rundir, "run.json"), "w") as f:
        json.dump(info, f, indent=1)
    log(f"{dim}D {model} seed {seed}: fill done in {info['wall_s']:.0f} s, {info['n_rods']} rods, "
        f"height {info['fill_height'] * 1e3:.1f} mm, max speed {info['max_speed']:.3g} m/s")
    return info


def do_discharge(a, dim, model, seed, D, fill):
    rundir = os.path.join(a.out, f"{dim}d", f"{model}_s{seed}", f"D{D * 1e3:g}mm")
    done = finished(rundir)
    if done:
        return done
    if glob.glob(os.path.join(rundir, "checkpoints", "abort_*.ckpt")):  # deterministic: it would stop again
        raise RuntimeError(f"{rundir} was stopped by a solver guard before (remove it or use --fresh to rerun)")
    if os.path.isdir(rundir):
        shutil.rmtree(rundir)
    T0 = T_FILL[dim]
    sets = model_sets(dim, model, seed) + floor_sets(dim, D) + [
        f"simulation.duration={T0 + T_MAX[dim]}", f"output.checkpoint_every={POLL_CKPT}", "output.vtk_every=0"]
    log(f"{dim}D {model} seed {seed}: D = {D * 1e3:g} mm")
    t0 = time.time()
    p = start_rodem(rodem_cmd(a.rodem, dim, rundir, sets, restart=fill["checkpoint"]))
    status, n0 = "ended", fill["n_rods"]
    path = os.path.join(rundir, "discharge.csv")
    while reap(p, block=False) is None:
        time.sleep(2.0)
        for c in sorted(glob.glob(os.path.join(rundir, "checkpoints", "t_*.ckpt")))[:-1]:
            os.remove(c)
        rows = [r for r in read_discharge(path) if r["t"] > T0 + 1e-9]
        if not rows:
            continue
        last = rows[-1]
        if last["discharged_count"] >= STOP_FRAC[dim] * n0:
            status = "stopped"
        else:
            moved = [r["t"] for r in rows if r["discharged_count"] < last["discharged_count"]]
            since = moved[-1] if moved else T0
            if last["t"] - since > JAM_S and last["in_hopper_count"] > 0:
                status = "jammed"
        if status != "ended":
            p.terminate()
            reap(p)
            break
    if p.returncode not in (0, None) and status == "ended":
        raise RuntimeError(f"rodem failed ({p.returncode}) in {rundir}")
    shutil.rmtree(os.path.join(rundir, "checkpoints"), ignore_errors=True)
    info = dict(D=D, status=status, wall_s=time.time() - t0, cpu_s=getattr(p, "cpu_s", None), n0=n0)
    with open(os.path.join(rundir, "run.json"), "w") as f:
        json.dump(info, f, indent=1)
    rows = read_discharge(path)
    log(f"{dim}D {model} seed {seed}: D = {D * 1e3:g} mm {status} after {info['wall_s']:.0f} s wall, "
        f"{rows[-1]['discharged_count'] if rows else 0:.0f}/{n0} out by t = {rows[-1]['t'] if rows else 0:.3f} s")
    return info


# ---------------------------------------------------------------------------------------------
# Analysis.
def linfit(t, m):
    n = len(t)
    mt, mm = sum(t) / n, sum(m) / n
    sxx = sum((x - mt) ** 2 for x in t)
    return sum((x - mt) * (y - mm) for x, y in zip(t, m)) / sxx if sxx > 0 else float("nan")


def steady_rate(rows, t_open, n0, LO, HI, jammed=False, min_span=0.2):
    """W [kg/s] while the discharged count goes from LO*n0 to HI*n0, the rates of the window's
    halves, a standard error from 5 blocks, the number rate [rods/s] and the window's times. A
    run that jammed inside the window is measured up to JAM_MARGIN rods before the jam (the rate
    of the flowing avalanche) if that still spans min_span of the rods; else None. So is a run
    that was interrupted before the end of its window (jammed=True too)."""
    if not rows:
        return None
    hi = HI
    if jammed:
        hi = min(HI, (rows[-1]["discharged_count"] - JAM_MARGIN) / n0)
        if hi - LO < min_span:
            return None
    elif rows[-1]["discharged_count"] < HI * n0:
        return None
    pts = [r for r in rows if r["t"] > t_open and LO * n0 <= r["discharged_count"] <= hi * n0]
    if len(pts) < 10:
        return None
    t = [r["t"] for r in pts]
    m = [r["discharged_mass"] for r in pts]
    c = [r["discharged_count"] for r in pts]
    h = len(pts) // 2
    nb = 5
    blocks = [linfit(t[i * len(t) // nb:(i + 1) * len(t) // nb + 1], m[i * len(t) // nb:(i + 1) * len(t) // nb + 1])
              for i in range(nb)]
    mb = sum(blocks) / nb
    se = math.sqrt(sum((x - mb) ** 2 for x in blocks) / (nb - 1) / nb)
    return dict(W=linfit(t, m), W1=linfit(t[:h + 1], m[:h + 1]), W2=linfit(t[h:], m[h:]), se=se,
                rods_per_s=linfit(t, c), t_lo=t[0], t_hi=t[-1], blocks=blocks, hi=hi)


def local_rates(rows, t_open, n0, top=1.0, nbin=10):
    """Rate [kg/s] in nbin bins of the discharged fraction from 0 to top (steadiness plot)."""
    out = []
    for i in range(nbin):
        lo, hi = top * i / nbin, top * (i + 1) / nbin
        pts = [r for r in rows if r["t"] > t_open and lo * n0 <= r["discharged_count"] <= hi * n0]
        if len(pts) >= 4 and pts[-1]["discharged_count"] >= 0.9 * hi * n0:
            out.append(((lo + hi) / 2, linfit([r["t"] for r in pts], [r["discharged_mass"] for r in pts])))
    return out


def free_converged(v):
    """Whether the free fit's output (parsed) is a usable estimate."""
    try:
        n, en = float(v["n"][0]), float(v["n"][1])
    except (KeyError, IndexError, ValueError):
        return False
    return v.get("status", [""])[0] == "success" and en < 1.0 and 0.05 < n < 10


def run_fit(a, base, table, deq, n_exp, mode, tag):
    path = os.path.join(base, f"fit_input_{tag}.txt")
    with open(path, "w") as f:
        for D, W, se in table:
            f.write("%.9g %.9g %.9g\n" % (D, W, se))
    cmd = [a.fit, path, repr(deq), str(n_exp)] + ([mode] if mode else [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    vals = {}
    for ln in r.stdout.splitlines():
        p = ln.split()
        if len(p) >= 2:
            vals[p[0]] = p[1:]
    return r.stdout + r.stderr, vals


def analyse(a, dim, results, fills):
    """results: {(model, seed, D): info}; writes table.csv, fits, plots; returns report lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = os.path.join(a.out, f"{dim}d")
    rod = ROD[dim]
    size, deq = rod_size(dim, rod["spheres"], rod["spacing"], rod["diameter"])
    ell = tip_length(rod)
    T0 = T_FILL[dim]
    rows_out, curves = [], {}
    for (model, seed, D), info in sorted(results.items()):
        rows = read_discharge(os.path.join(base, f"{model}_s{seed}", f"D{D * 1e3:g}mm", "discharge.csv"))
        n0 = info["n0"]
        st = steady_rate(rows, T0, n0, LO[dim], HI[dim], info["status"] in ("jammed", "unfinished"), MIN_SPAN[dim])
        out = rows[-1]["discharged_count"] if rows else 0
        rows_out.append(dict(model=model, seed=seed, D=D, status=info["status"], n0=n0, out=out, wall_s=info["wall_s"],
                             st=st, local=local_rates(rows, T0, n0, LOCAL_TOP[dim])))
        curves[(model, seed, D)] = rows
    with open(os.path.join(base, "table.csv"), "w") as f:
        f.write("model,seed,D_m,D_over_tip_length,status,rods_at_opening,rods_out,W_kg_s,W_se_kg_s,W_first_half,"
                "W_second_half,rods_per_s,window_t0,window_t1,wall_s\n")
        for r in rows_out:
            st = r["st"] or {}
            f.write(",".join(str(x) for x in [
                r["model"], r["seed"], "%.6g" % r["D"], "%.4g" % (r["D"] / ell), r["status"], r["n0"], "%.0f" % r["out"],
                "%.6g" % st.get("W", float("nan")), "%.3g" % st.get("se", float("nan")),
                "%.6g" % st.get("W1", float("nan")), "%.6g" % st.get("W2", float("nan")),
                "%.6g" % st.get("rods_per_s", float("nan")), "%.6g" % st.get("t_lo", float("nan")),
                "%.6g" % st.get("t_hi", float("nan")), "%.0f" % r["wall_s"]]) + "\n")
    # Superposed, seed-averaged table for the fit.
    sup = {}
    for r in rows_out:
        if r["model"] == "superposed" and r["st"]:
            sup.setdefault(r["D"], []).append(r["st"])
    table = []
    for D in sorted(sup):
        ws = [s["W"] for s in sup[D]]
        W = sum(ws) / len(ws)
        se_b = math.sqrt(sum(s["se"] ** 2 for s in sup[D])) / len(ws)
        se_s = math.sqrt(sum((w - W) ** 2 for w in ws) / (len(ws) - 1) / len(ws)) if len(ws) > 1 else 0.0
        table.append((D, W, max(se_b, se_s, 0.01 * W)))  # at least 1 %: the window choice alone moves W that much
    L = []
    jammed = [r for r in rows_out if r["status"] == "jammed" and not r["st"]]
    partial = [r for r in rows_out if r["status"] == "jammed" and r["st"]]
    cut = [r for r in rows_out if r["status"] == "unfinished"]
    fits = {}
    if len(table) >= 4:
        fits["free"] = run_fit(a, base, table, deq, N_EXPECTED[dim], None, "free")
    ksens, nprof = [], []
    if len(table) >= 3:
        fits["fixed"] = run_fit(a, base, table, deq, N_EXPECTED[dim], "fixed", "fixed_n")
        for nf in N_PROFILE:
            txt, v = run_fit(a, base, table, deq, nf, "fixed", f"fixn{nf}")
            if "k" in v and "chi2" in v:
                nprof.append((nf, float(v["k"][0]), float(v["k"][1]), float(v["chi2"][0]), int(v["dof"][0])))
        for kf in K_SENSITIVITY:
            txt, v = run_fit(a, base, table, deq, N_EXPECTED[dim], f"fixk={kf}", f"fixk{kf}")
            if "n" in v and "chi2" in v:
                ksens.append((kf, float(v["n"][0]), float(v["n"][1]), float(v["chi2"][0]), int(v["dof"][0])))
    with open(os.path.join(base, "fit.txt"), "w") as f:
        for k, (txt, _) in fits.items():
            f.write(f"# {k}\n{txt}\n")
    # W vs D.
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=120)
    if table:
        ax.errorbar([x[0] * 1e3 for x in table], [x[1] * 1e3 for x in table], yerr=[2 * x[2] * 1e3 for x in table],
                    fmt="o", color="C0", capsize=3, label="superposed, mean (error bars 2 s.e.)")
    for r in jammed:
        ax.plot([r["D"] * 1e3], [0], "x", color="k", label="jammed (excluded)")
    Dmax = max([x[0] for x in table] + [w for w in WIDTHS[dim]])
    Ds = [Dmax * i / 200 for i in range(201)]
    styles = {"free": ("-", "C0"), "fixed": ("--", "C2")}
    singles = [r for r in rows_out if r["model"] == "superposed" and r["st"]]
    if len({r["seed"] for r in singles}) > 1:
        ax.plot([r["D"] * 1e3 for r in singles], [r["st"]["W"] * 1e3 for r in singles], ".", color="C0", alpha=0.5,
                label="superposed, single packings")
    for k, (_, v) in fits.items():
        if k == "free" and not free_converged(v):
            continue
        if all(x in v for x in ("n", "C", "k")):
            n, C, kk = float(v["n"][0]), float(v["C"][0]), float(v["k"][0])
            ax.plot([x * 1e3 for x in Ds], [1e3 * C * max(x - kk * deq, 0) ** n for x in Ds], styles[k][0],
                    color=styles[k][1], label=("fit" if k == "free" else "fit with n fixed") + f": n = {n:.2f}, k = {kk:.2f}")
    if "free" in fits and not free_converged(fits["free"][1]):
        ax.plot([], [], " ", label="free fit (n, C, k): not determined")
    bumpy = [r for r in rows_out if r["model"] == "bumpy" and r["st"]]
    if bumpy:
        ax.plot([r["D"] * 1e3 for r in bumpy], [r["st"]["W"] * 1e3 for r in bumpy], "s", color="C3",
                label="bumpy (same d, length)")
    ax.set_xlim(0, Dmax * 1.05e3)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("outlet width D [mm]")
    ax.set_ylabel("steady flow rate W [g/s]" + (" (1 mm thick)" if dim == 2 else ""))
    ax.set_title(f"{dim}D flat-bottomed silo: W = C (D - k d_eq)^n, expected n = {N_EXPECTED[dim]}", fontsize=9)
    h, lab = ax.get_legend_handles_labels()
    uniq = dict(zip(lab, h))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(base, "beverloo.png"))
    plt.close(fig)
    # Steadiness: discharged mass vs time, and the local rate vs the discharged fraction.
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), dpi=110)
    for i, r in enumerate(rows_out):
        rows = [x for x in curves[(r["model"], r["seed"], r["D"])] if x["t"] >= T0]
        lab = f"{r['model']} s{r['seed']} D = {r['D'] * 1e3:g} mm" + (f" ({r['status']})" if r["status"] in ("jammed", "unfinished") else "")
        ls = "-" if r["model"] == "superposed" else ":"
        ax1.plot([x["t"] - T0 for x in rows], [x["discharged_mass"] * 1e3 for x in rows], ls, color=f"C{i % 10}", label=lab)
        if r["st"]:
            ax1.axvspan(r["st"]["t_lo"] - T0, r["st"]["t_hi"] - T0, color=f"C{i % 10}", alpha=0.06)
        if r["local"] and r["st"]:
            ax2.plot([x[0] for x in r["local"]], [x[1] / r["st"]["W"] for x in r["local"]], "o" + ls, color=f"C{i % 10}",
                     ms=3, label=lab)
    ax1.set_xlabel("time since opening [s]")
    ax1.set_ylabel("discharged mass [g]")
    ax1.legend(fontsize=6)
    ax2.axvspan(LO[dim], HI[dim], color="grey", alpha=0.1, label="fit window")
    ax2.axhline(1, color="k", lw=0.5)
    ax2.set_xlabel("discharged fraction of the rods in the bin at opening")
    ax2.set_ylabel(f"rate in {10 * LOCAL_TOP[dim]:.2g} % bins / steady W")
    ax2.set_ylim(0, 2)
    fig.suptitle(f"{dim}D: steadiness of the discharge", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(base, "steadiness.png"))
    plt.close(fig)
    # Report.
    f0 = fills.get(("superposed", 1))
    L += [f"## {dim}D", ""]
    if dim == 2:
        L += [f"Bin {2 * HALF_WIDTH[2] * 1e3:.0f} mm wide with a flat floor; rods d = {rod['diameter'] * 1e3:g} mm, "
              f"N = {rod['spheres']}, s = {rod['spacing'] * 1e3:g} mm (tip-to-tip length l = {ell * 1e3:g} mm), disks "
              f"{THICKNESS_2D * 1e3:g} mm thick. d_eq = diameter of the disk of the rod's area "
              f"({size * 1e6:.3f} mm^2) = {deq * 1e3:.3f} mm."]
    else:
        L += [f"Square bin {2 * HALF_WIDTH[3] * 1e3:.0f} x {2 * HALF_WIDTH[3] * 1e3:.0f} mm with a flat floor and a square "
              f"outlet D x D; rods d = {rod['diameter'] * 1e3:g} mm, N = {rod['spheres']}, s = {rod['spacing'] * 1e3:g} mm "
              f"(l = {ell * 1e3:g} mm). d_eq = diameter of the sphere of the rod's volume ({size * 1e9:.3f} mm^3) = "
              f"{deq * 1e3:.3f} mm."]
    for (model, seed), fi in sorted(fills.items()):
        L.append(f"Fill ({model}, seed {seed}): {fi['n_rods']} rods ({fi['dropped']} dropped by the sources), pile "
                 f"{fi['fill_height'] * 1e3:.0f} mm high (99th percentile of the centres), max speed at the opening "
                 f"{fi['max_speed'] * 1e3:.2g} mm/s; dt = {fi['time_step']:.3g} s; {fi['wall_s']:.0f} s wall.")
    L += ["", f"W: slope of discharged mass vs time while {LO[dim]:.0%} to {HI[dim]:.0%} of the rods in the bin at opening are out "
          "(the fill height then goes from about "
          + (f"{(1 - LO[dim]) * f0['fill_height'] * 1e3:.0f} to {(1 - HI[dim]) * f0['fill_height'] * 1e3:.0f} mm" if f0 else "?")
          + "); s.e. from 5 blocks of the window; halves: the slopes of the window's two halves.", "",
          "| model | seed | D [mm] | D/l | status | W [g/s] | s.e. | 1st half | 2nd half | halves differ | rods/s | wall [s] |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows_out:
        st = r["st"]
        if st:
            stat = (f"jammed at {100 * r['out'] / r['n0']:.0f} %" if r["status"] == "jammed" else
                    f"unfinished at {100 * r['out'] / r['n0']:.1f} %" if r["status"] == "unfinished" else r["status"])
            L.append(f"| {r['model']} | {r['seed']} | {r['D'] * 1e3:g} | {r['D'] / ell:.2f} | {stat} | "
                     f"{st['W'] * 1e3:.4g} | {st['se'] * 1e3:.2g} | {st['W1'] * 1e3:.4g} | {st['W2'] * 1e3:.4g} | "
                     f"{100 * (st['W2'] - st['W1']) / st['W']:+.1f} % | {st['rods_per_s']:.0f} | {r['wall_s']:.0f} |")
        else:
            L.append(f"| {r['model']} | {r['seed']} | {r['D'] * 1e3:g} | {r['D'] / ell:.2f} | {r['status']} "
                     f"({r['out']:.0f}/{r['n0']} out) | - | - | - | - | - | - | {r['wall_s']:.0f} |")
    L.append("")
    if jammed:
        L += ["Excluded from the fit (jammed, no rod out for %.1f s, before the window spanned %.0f %% of the rods): %s." % (
            JAM_S, 100 * MIN_SPAN[dim], ", ".join(f"{r['model']} D = {r['D'] * 1e3:g} mm seed {r['seed']} "
                                             f"({r['out']:.0f}/{r['n0']} rods out)" for r in jammed)), ""]
    if partial:
        L += ["Jammed inside the window, measured up to %d rods before the jam (the flowing avalanche's rate): %s." % (
            JAM_MARGIN, ", ".join(f"{r['model']} D = {r['D'] * 1e3:g} mm seed {r['seed']} (window {100 * LO[dim]:.0f}-"
                                  f"{100 * r['st']['hi']:.0f} %)" for r in partial)), ""]
    if cut:
        L += ["**Unfinished** (interrupted before the run stopped; no run.json, so `scripts/beverloo.sh` reruns them), "
              "measured on the rods out so far where the window spans at least %.0f %% of the rods, else left out: %s." % (
                  100 * MIN_SPAN[dim], ", ".join(
                      f"D = {r['D'] * 1e3:g} mm seed {r['seed']} ({r['out']:.0f}/{r['n0']} out; "
                      + (f"window {100 * LO[dim]:.1f}-{100 * r['st']['hi']:.1f} %)" if r["st"] else "left out)")
                      for r in cut)), ""]
    unsteady = [r for r in rows_out if r["st"] and abs(r["st"]["W2"] - r["st"]["W1"]) > 0.1 * r["st"]["W"]]
    steady = [r for r in rows_out if r["st"]]
    if steady:
        worst = max(abs(r["st"]["W2"] - r["st"]["W1"]) / r["st"]["W"] for r in steady)
        L += [f"Steadiness: the two halves of the window differ by at most {100 * worst:.1f} % "
              f"({len(unsteady)} of {len(steady)} runs by more than 10 %); "
              f"see steadiness.png (the rate in {10 * LOCAL_TOP[dim]:.2g} % bins of the discharged fraction).", ""]
    L += [f"Fit W = C (D - k d_eq)^n (GSL trust-region Levenberg-Marquardt, residuals weighted by the s.e. of W; "
          f"parameter errors scaled by sqrt(chi^2/dof)) on {len(table)} widths:", ""]
    for k, (txt, v) in fits.items():
        L += [("free n, C, k:" if k == "free" else f"n fixed at {N_EXPECTED[dim]}:"), "", "```", txt.strip(), "```", ""]
    if nprof:
        L += ["chi^2 profile: the best k at fixed n (k < 0 would make the effective outlet wider than D):", "",
              "| n (fixed) | k (units of d_eq) | s.e. | chi^2 / dof |", "|---|---|---|---|"]
        L += [f"| {nf:g} | {kk:.2f} | {ek:.2f} | {c2:.2f} / {dof} |" for nf, kk, ek, c2, dof in nprof]
        L.append("")
    if ksens:
        L += ["n with k held fixed (how strongly n and k trade off on these widths):", "",
              "| k (units of d_eq) | n | s.e. | chi^2 / dof |", "|---|---|---|---|"]
        L += [f"| {kf:g} | {n:.2f} | {en:.2f} | {c2:.2f} / {dof} |" for kf, n, en, c2, dof in ksens]
        L.append("")
    if "free" in fits and "n" in fits["free"][1]:
        v = fits["free"][1]
        n, en = float(v["n"][0]), float(v["n"][1])
        if free_converged(v):
            ok = abs(n - N_EXPECTED[dim]) <= 0.3
            L += [f"**Free fit: n = {n:.2f} +- {en:.2f}** (expected {N_EXPECTED[dim]}); within +-0.3: "
                  f"**{'yes' if ok else 'no'}**.", ""]
        else:
            L += [f"**Free fit: not determined** (GSL: {' '.join(v.get('status', ['?']))}; n = {n:.3g} +- {en:.3g}): on "
                  "these widths and errors n and k are degenerate; see the fixed-k table.", ""]
    elif len(table) < 4:
        L += [f"Free fit not done: {len(table)} usable widths (need 4).", ""]
    # Bumpy vs superposed.
    pairs = []
    for r in rows_out:
        if r["model"] == "bumpy" and r["st"] and r["D"] in sup:
            ws = sum(s["W"] for s in sup[r["D"]]) / len(sup[r["D"]])
            ns = sum(s["rods_per_s"] for s in sup[r["D"]]) / len(sup[r["D"]])
            pairs.append((r["D"], r["st"]["W"], ws, r["st"]["rods_per_s"], ns))
    if pairs and dim in BUMPY:
        bs, bd = rod_size(dim, BUMPY[dim]["spheres"], BUMPY[dim]["spacing"], rod["diameter"])
        L += [f"Bumpy (N = {BUMPY[dim]['spheres']}, s = d, same d and length l; {bs * 1e6:.3f} mm^2, so "
              f"{bs / size:.3f} of the superposed rod's mass) vs superposed:", "",
              "| D [mm] | W bumpy [g/s] | W superposed [g/s] | mass-rate ratio | rods/s bumpy | rods/s superposed | "
              "number-rate ratio |", "|---|---|---|---|---|---|---|"]
        for D, wb, ws, nb, ns in pairs:
            L.append(f"| {D * 1e3:g} | {wb * 1e3:.4g} | {ws * 1e3:.4g} | {wb / ws:.3f} | {nb:.0f} | {ns:.0f} | {nb / ns:.3f} |")
        L.append("")
    return L


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rodem", default="build/rodem")
    ap.add_argument("--fit", default="build/rodem_beverloo_fit")
    ap.add_argument("--out", default="results/beverloo")
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--seeds", type=int, default=3, help="2D fills (packings) of superposed rods; seeds after the "
                    "first skip the widths in SEED1_ONLY")
    ap.add_argument("--seeds3", type=int, default=1, help="3D fills of superposed rods")
    ap.add_argument("--jobs", type=int, default=2, help="rodem processes at once (each single-threaded)")
    ap.add_argument("--no-bumpy", action="store_true")
    ap.add_argument("--fresh", action="store_true", help="rerun everything (default: reuse finished runs)")
    ap.add_argument("--analyse-only", action="store_true")
    ap.add_argument("--write-scenes", action="store_true", help="write data/beverloo_{2,3}d.toml and exit")
    a = ap.parse_args()
    if a.write_scenes:
        for d in (2, 3):
            write_scene(d)
        return
    a.rodem, a.fit = os.path.abspath(a.rodem), os.path.abspath(a.fit)
    if a.fresh and os.path.isdir(a.out):
        shutil.rmtree(a.out)
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    # Order of preference: the superposed fills, the 2D then 3D discharges, the bumpy fill and
    # discharges, each set narrowest outlet first (the longest runs); a discharge starts once its
    # fill is done, so a free slot takes the first job that can run.
    seeds = {2: range(1, a.seeds + 1), 3: range(1, a.seeds3 + 1)}

    def widths(d, s):
        return [D for D in sorted(WIDTHS[d]) if s == 1 or D not in SEED1_ONLY.get(d, [])]

    def make_plan(dims):
        plan = [("fill", d, "superposed", s) for d in dims for s in seeds[d]]
        plan += [("dis", 2, "superposed", s, D) for s in seeds[2] for D in widths(2, s) if 2 in dims]
        plan += [("dis", d, "superposed", s, D) for d in dims if d != 2 for s in seeds[d] for D in widths(d, s)]
        bumpy = [d for d in dims if d in BUMPY and not a.no_bumpy]
        plan += [("fill", d, "bumpy", 1) for d in bumpy]
        plan += [("dis", d, "bumpy", 1, D) for d in bumpy for D in BUMPY_WIDTHS[d]]
        return plan
    plan = make_plan(a.dims)
    # The report covers both dimensions, with whatever runs are on disk (so `--dims 3` keeps the
    # 2D section of the report, from the 2D runs made before).
    report_plan = make_plan([2, 3])
    signal.signal(signal.SIGTERM, stop_children)
    signal.signal(signal.SIGINT, stop_children)
    done_fill, failed = {}, set()
    if not a.analyse_only:
        pending, running = list(plan), {}
        ex = cf.ThreadPoolExecutor(max_workers=a.jobs)
        while pending or running:
            for p in list(pending):
                if len(running) >= a.jobs:
                    break
                if p[0] == "fill":
                    running[ex.submit(do_fill, a, *p[1:])] = p
                    pending.remove(p)
                elif p[1:4] in done_fill:
                    running[ex.submit(do_discharge, a, *p[1:], done_fill[p[1:4]])] = p
                    pending.remove(p)
                elif p[1:4] in failed:
                    pending.remove(p)
            if not running:
                break
            fin, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
            for fut in fin:
                p = running.pop(fut)
                try:
                    info = fut.result()
                    if p[0] == "fill":
                        done_fill[p[1:]] = info
                except Exception as e:  # noqa: BLE001
                    log(f"run {p} failed: {e}")
                    failed.add(p[1:])
            write_report(a, report_plan, start)
        ex.shutdown()
    write_report(a, report_plan, start, echo=True)


def write_report(a, plan, start, echo=False):
    fills, results, aborted = {}, {}, []
    for p in plan:
        rd = os.path.join(a.out, f"{p[1]}d", f"{p[2]}_s{p[3]}", "fill" if p[0] == "fill" else f"D{p[4] * 1e3:g}mm")
        info = finished(rd)
        if info:
            (fills if p[0] == "fill" else results)[(p[1], p[2], p[3]) if p[0] == "fill" else (p[1], p[2], p[3], p[4])] = info
        elif glob.glob(os.path.join(rd, "checkpoints", "abort_*.ckpt")):
            aborted.append((p, os.path.basename(glob.glob(os.path.join(rd, "checkpoints", "abort_*.ckpt"))[0])))
        elif p[0] == "dis" and (p[1], p[2], p[3]) in fills and os.path.exists(os.path.join(rd, "discharge.csv")):
            # Running or interrupted: reported as unfinished (measured so far, clearly labelled).
            t_start = os.path.getmtime(os.path.join(rd, "walls.csv")) if os.path.exists(os.path.join(rd, "walls.csv")) \
                else os.path.getmtime(rd)
            results[(p[1], p[2], p[3], p[4])] = dict(D=p[4], status="unfinished", n0=fills[(p[1], p[2], p[3])]["n_rods"],
                                                     wall_s=os.path.getmtime(os.path.join(rd, "discharge.csv")) - t_start)
    report = ["# Beverloo study (`scripts/beverloo.sh`)", "",
              "Steady discharge rate W of a flat-bottomed silo vs outlet width D, fitted by "
              "W = C (D - k d_eq)^n. Generated by `verification/hopper/beverloo.py`; design, history and limits in "
              "`verification/hopper/BEVERLOO.md`; "
              f"scenes `data/beverloo_2d.toml`, `data/beverloo_3d.toml`. Study wall time of this call: "
              f"{time.time() - start:.0f} s (runs reused from earlier calls not counted; per-run wall times below).", ""]
    for dim in (2, 3):
        fd = {(k[1], k[2]): v for k, v in fills.items() if k[0] == dim}
        rd = {(k[1], k[2], k[3]): v for k, v in results.items() if k[0] == dim}
        if rd:
            report += analyse(a, dim, rd, fd)
        ab = [(p, f) for p, f in aborted if p[1] == dim]
        if ab:
            report += [f"{dim}D runs stopped by a solver guard (no result; the state is in RUNDIR/checkpoints/; "
                       "docs/design.md, why the overlap guard stays): "
                       + ", ".join(f"{p[2]} seed {p[3]} D = {p[4] * 1e3:g} mm ({f})" for p, f in ab) + ".", ""]
    for dim in (2, 3):
        runs = [v for k, v in list(fills.items()) + list(results.items()) if k[0] == dim]
        if not runs:
            continue
        tot = sum(v["wall_s"] for v in runs)
        cpu = [v["cpu_s"] for v in runs if v.get("cpu_s")]
        report += [f"{dim}D: sum of the {len(runs)} runs' wall times: {tot:.0f} s ({tot / 60:.0f} min), up to 2 "
                   "single-threaded rodem processes at once on a shared machine"
                   + (f"; CPU time of the {len(cpu)} runs that recorded it: {sum(cpu):.0f} s ({sum(cpu) / 60:.0f} min)"
                      if cpu else "") + ".", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(report) + "\n")
    if echo:
        print("\n".join(report))


if __name__ == "__main__":
    sys.exit(main())
