# SPDX-License-Identifier: MIT
"""Restitution of a tilted rod against the normal stiffness k_n, with a progress bar.

The rod of Figs. 6/7 at beta = 45 deg hits a frictionless wall at V- = 2 m/s. Its centre-of-mass
restitution V+/V- tends to the rigid-body value of Eq. 3 as k_n grows: a softer contact lets the
rod turn during the contact (the model error of docs/verification.md)."""
import argparse, math, pathlib, sys, tomllib
import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
import numpy as np, rodem

ap = argparse.ArgumentParser(); ap.add_argument("--out", default="out/restitution_stiffness")
ap.add_argument("--quick", action="store_true"); args = ap.parse_args()
out = pathlib.Path(args.out); out.mkdir(parents=True, exist_ok=True)
scene = tomllib.load(open(pathlib.Path(__file__).parents[2] / "data" / "drop_bounce_3d.toml", "rb"))
stiffness = np.logspace(4.5, 8, 3 if args.quick else 8)   # N/m
e, v0 = scene["material"][0]["restitution"], 2.0


def bar(done, total, label, shown=[-1]):
    n = int(40 * done / total)
    if n == shown[0]: return
    shown[0] = n
    sys.stderr.write(f"\r{label} [{'#' * n}{'.' * (40 - n)}] {100 * done / total:5.1f} %"); sys.stderr.flush()


rows = []
for k, kn in enumerate(stiffness):
    sim = rodem.Simulation(rodem.Scene(scene, overrides={"material.0.stiffness": float(kn), "simulation.duration": 2e-4}))
    end = sim.steps_at(sim.scene.duration)
    touched = []
    def step_done(s):   # the bar over all runs; stop once the first contact is over
        bar(k + s.steps / end, len(stiffness), f"k_n = {kn:8.2e} N/m")
        touched.append(bool(np.any(s.forces != 0.0)))
        return not (any(touched) and not touched[-1])
    sim.run(every=2 * sim.dt, callback=step_done)
    rows.append([kn, sim.velocities[0, 2] / v0])
bar(len(stiffness), len(stiffness), "done"); sys.stderr.write("\n")
r = np.array(rows)
m, i_perp, a = sim.masses[0], sim.inertias[0, 0], 0.5 * (scene["rod"][0]["spheres"] - 1) * scene["rod"][0]["spacing"] / math.sqrt(2)
rigid = e - a * m * a * (1 + e) / (i_perp + m * a * a)   # Eq. 3 / V- with Eq. 2
np.savetxt(out / "restitution_stiffness.csv", r, delimiter=",", header="stiffness_N_per_m,restitution", comments="")
plt.semilogx(r[:, 0], r[:, 1], "o-", label="rodem"); plt.axhline(rigid, color="k", ls="--", label="rigid body (Eq. 3)")
plt.xlabel("k_n [N/m]"); plt.ylabel("V+ / V-"); plt.legend(); plt.tight_layout(); plt.savefig(out / "restitution_stiffness.png", dpi=120)
gap = np.abs(r[:, 1] - rigid)
print(f"restitution_stiffness: |V+/V- - Eq. 3| from {gap[0]:.3g} (k_n = {r[0, 0]:.0e}) to {gap[-1]:.3g} (k_n = {r[-1, 0]:.0e})")
raise SystemExit(0 if gap[-1] < gap[0] and gap[-1] < 0.01 else 1)   # converges to the rigid-body value
