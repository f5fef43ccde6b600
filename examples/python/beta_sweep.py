# SPDX-License-Identifier: MIT
"""Figs. 6/7: a rod of 21 spheres shot at a wall at angle beta; omega+ and V+ against Eq. 2/3."""
import argparse, math, pathlib, tomllib
import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
import numpy as np, rodem

ap = argparse.ArgumentParser(); ap.add_argument("--out", default="out/beta_sweep"); ap.add_argument("--quick", action="store_true")
args = ap.parse_args(); out = pathlib.Path(args.out); out.mkdir(parents=True, exist_ok=True)
scene = tomllib.load(open(pathlib.Path(__file__).parents[2] / "data" / "drop_bounce_3d.toml", "rb"))
rod = scene["rod"][0]; e, v0, half_l = 0.8, 2.0, (rod["spheres"] - 1) * rod["spacing"] / 2   # L = (N - 1) s
betas = np.arange(0, 90, 20 if args.quick else 10)
rows = []
for beta in np.radians(betas):
    rod["axis"] = [math.sin(beta), 0.0, math.cos(beta)]
    rod["position"] = [0.0, 0.0, 0.5e-3 + 10e-6 + half_l * math.cos(beta)]   # lowest sphere 10 um above the wall
    sim = rodem.Simulation(scene)
    touched = []   # stop right after the first contact ends (no gravity: the forces are the contact's)
    def contact_over(s):
        touched.append(bool(np.any(s.forces != 0.0)))
        return not (any(touched) and not touched[-1])
    sim.run(every=2 * sim.dt, callback=contact_over)
    m, i_perp, a = sim.masses[0], sim.inertias[0, 0], half_l * math.sin(beta)
    w_th = m * a * (1 + e) * v0 / (i_perp + m * a * a)                 # Eq. 2
    rows.append([math.degrees(beta), abs(sim.angular_velocities[0, 1]), w_th, sim.velocities[0, 2], e * v0 - a * w_th])  # Eq. 3
r = np.array(rows)
np.savetxt(out / "beta_sweep.csv", r, delimiter=",", header="beta_deg,omega_sim,omega_eq2,v_sim,v_eq3", comments="")
fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
for k, (col, name) in enumerate([(1, "omega+ [rad/s] (Fig. 6)"), (3, "V+ [m/s] (Fig. 7)")]):
    ax[k].plot(r[:, 0], r[:, col + 1], "-", label="Eq. 2/3"); ax[k].plot(r[:, 0], r[:, col], "o", label="rodem")
    ax[k].set_xlabel("beta [deg]"); ax[k].set_ylabel(name); ax[k].legend()
fig.tight_layout(); fig.savefig(out / "beta_sweep.png", dpi=120)
err = max(np.max(np.abs(r[:, 3] - r[:, 4]) / v0), np.max(np.abs(r[:, 1] - r[:, 2]) / (2 * v0 / (2 * half_l))))
print(f"beta_sweep: largest error {100 * err:.2f} % (scaled by V- and 2 V-/L); wrote {out}/beta_sweep.png")
raise SystemExit(0 if err < 0.02 else 1)   # the paper's bound
