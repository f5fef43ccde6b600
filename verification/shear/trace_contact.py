#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The deepest contact of a shear-study scene, step by step (docs/shear.md, "The log pile across the
sheared faces"): the scene of shear_study.py for a model, rod length and inertial number, with the
box-height control's time given in inertial times t_i = d sqrt(rho / p) if wanted, stepped with the
Python module; from step FROM on, every EVERY steps, the deepest contact's overlap, its two bodies
(storage order) and their heights, its normal, and the overlaps of every sphere pair those two
bodies touch with. Stops at the end or when the run stops on a guard (the message is printed).

  PYTHONPATH=build/python verification/shear/trace_contact.py --model bumpy --length-d 5 --min-rods 300 \\
      --inertial 0.03 --control-ti 5 --odd --from 1530 --steps 70
  ... --write-scene odd.toml      # the scene only (then rodem run odd.toml --set output.stress_every=10)
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.append(os.path.join(os.path.dirname(os.path.dirname(HERE)), "build", "python"))
import shear_study  # noqa: E402


def scene_text(args):
    text, _, _, n_rods = shear_study.scene(args.model, args.length_d, args.inertial, args.mu, args.min_rods, 20.0,
                                           even=not args.odd, control_ti=args.control_ti)
    return text, n_rods


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="bumpy", help="bumpy, superposed:ALPHA or spherocylinder")
    ap.add_argument("--length-d", type=float, default=5.0)
    ap.add_argument("--min-rods", type=int, default=300)
    ap.add_argument("--inertial", type=float, default=0.03)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--control-ti", type=float, default=0.0, help="pressure_time in t_i (0: the study's)")
    ap.add_argument("--odd", action="store_true", help="the layer count as computed (the study makes it even)")
    ap.add_argument("--from", dest="start", type=int, default=0, help="first step traced")
    ap.add_argument("--steps", type=int, default=100, help="steps traced")
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--write-scene", default="", help="write the scene to this file and stop")
    args = ap.parse_args()
    text, n_rods = scene_text(args)
    if args.write_scene:
        with open(args.write_scene, "w") as f:
            f.write(text)
        print(f"wrote {args.write_scene}: {n_rods} rods")
        return 0
    import numpy as np
    import rodem
    sim = rodem.Simulation(load(rodem, text), force=True)
    d = shear_study.D
    try:
        sim.step(args.start)
        sim.record_contacts = True
        for k in range(args.steps):
            sim.step(1)
            if k % args.every:
                continue
            c = sim.contacts()
            ov = np.asarray(c["overlap"])
            m = int(np.argmax(ov))
            bi, bj = int(c["body_i"][m]), int(c["body_j"][m])
            x = np.asarray(sim.positions)
            pairs = [round(float(ov[q]) / d, 4) for q in range(len(ov)) if {c["body_i"][q], c["body_j"][q]} == {bi, bj}]
            print(f"step {sim.steps}: overlap {ov[m] / d:.4f} d, bodies {bi} {bj} at z = {x[bi][-1]:.5f} {x[bj][-1]:.5f} m, "
                  f"normal {np.round(np.asarray(c['normal'][m]), 3)}, sphere pairs {pairs}")
    except rodem.SimulationError as e:
        print(f"stopped: {e}")
    return 0


def load(rodem, text):
    """The scene of a TOML text (load_scene reads files)."""
    import tempfile
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(text)
    try:
        return rodem.load_scene(f.name)
    finally:
        os.unlink(f.name)


if __name__ == "__main__":
    sys.exit(main())
