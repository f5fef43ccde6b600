"""Case (b): binary head-on sphere impacts at the LAMMPS chute's stiffness (k_n = 2e5, d = 1,
density 1, LJ units), rodem's linear dashpot against LAMMPS's gran/hooke/history.

P pairs at once, far apart (no pair touches another), each pair's two spheres approaching at a
relative speed 2 with a random gap, so that the contact starts at a random phase of the step.
Error of a pair: its rebound ratio e_i = (v_B - v_A)+ / (v_A - v_B)- against the closed form of
that code's law: rodem's clipped dashpot rebounds with exactly e (the damping is solved from it);
LAMMPS's unclipped one, gamma_n chosen for e, rebounds with e as well in the dt -> 0 limit
(e = exp(-pi zeta / sqrt(1 - zeta^2))). Both codes therefore aim at the same e."""
import math
import random
from pathlib import Path

from common import (contact_time_unclipped, csv_row, gamma_per_mass, loop_time, read_dump,
                    read_rodem_state, rms, rodem_run, run_timed)

K_N = 2.0e5
MASS = math.pi / 6.0          # d = 1, density 1
V_REL = 2.0


def layout(pairs, e, seed):
    """Pair k: sphere A at p, sphere B at p + (1 + gap_k) x; lattice 3 x 2 x 2 apart."""
    n = math.ceil(pairs ** (1.0 / 3.0))
    t_c = contact_time_unclipped(K_N, MASS / 2.0, e)
    g_max = 0.5 * V_REL * t_c
    rng = random.Random(seed)
    out = []
    for k in range(pairs):
        i, j, l = k % n, (k // n) % n, k // (n * n)
        out.append(((3.0 * i, 2.0 * j, 2.0 * l), rng.uniform(0.0, g_max)))
    duration = g_max / V_REL + 2.5 * t_c
    return out, duration, n


def rodem_scene(path, pairs, e, spc, duration):
    head = f"""[simulation]
dimension = 3
duration = {duration!r}
time_step = 0
steps_per_contact = {spc!r}
gravity = [0.0, 0.0, 0.0]

[output]
directory = "out"

[[material]]
name = "m"
density = 1.0
contact = "linear"
stiffness = {K_N!r}
restitution = {e!r}
friction = 0.0
damping_mass = "body"
"""
    rods = []
    for (x, y, z), gap in pairs:
        for px, vx in ((x, 0.5 * V_REL), (x + 1.0 + gap, -0.5 * V_REL)):
            rods.append(f'[[rod]]\nmaterial = "m"\nmodel = "sphere"\ndiameter = 1.0\nspheres = 1\n'
                        f'position = [{px!r}, {y!r}, {z!r}]\nvelocity = [{vx!r}, 0.0, 0.0]\n')
    Path(path).write_text(head + "\n".join(rods))


def lammps_inputs(folder, pairs, n, e, dt, steps):
    box = (-2.0, 3.0 * n + 2.0, -2.0, 2.0 * n + 2.0, -2.0, 2.0 * n + 2.0)
    atoms, vels = [], []
    for k, ((x, y, z), gap) in enumerate(pairs):
        for s, (px, vx) in enumerate(((x, 0.5 * V_REL), (x + 1.0 + gap, -0.5 * V_REL))):
            i = 2 * k + s + 1
            atoms.append(f"{i} 1 1.0 1.0 {px!r} {y!r} {z!r}")
            vels.append(f"{i} {vx!r} 0 0 0 0 0")
    Path(folder, "data.pairs").write_text(
        f"binary impacts\n\n{2 * len(pairs)} atoms\n1 atom types\n\n{box[0]} {box[1]} xlo xhi\n{box[2]} {box[3]} ylo yhi\n"
        f"{box[4]} {box[5]} zlo zhi\n\nAtoms # sphere\n\n" + "\n".join(atoms) + "\n\nVelocities\n\n" + "\n".join(vels) + "\n")
    gamma = gamma_per_mass(K_N, MASS / 2.0, e)
    # The chute's pair style (bench/README.md), its friction off: head-on impacts have no tangential force.
    Path(folder, "in.pairs").write_text(f"""units lj
atom_style sphere
boundary f f f
newton off
comm_modify vel yes
read_data data.pairs
pair_style gran/hooke/history {K_N!r} NULL {gamma!r} NULL 0.0 0
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
timestep {dt!r}
fix 1 all nve/sphere
thermo 0
run {steps}
write_dump all custom final.dump id vx modify sort id format float %.17g
""")


def errors(vx_a, vx_b, e):
    errs = [((vb - va) / V_REL) / e - 1.0 for va, vb in zip(vx_a, vx_b)]
    return rms(errs), max(abs(x) for x in errs)


def run(a, work, rows, log):
    for e in a.e:
        pairs, duration, n = layout(a.pairs, e, a.seed)
        for spc in a.spc:
            d = Path(work) / f"binary_e{e:g}_spc{spc:g}"
            d.mkdir(parents=True, exist_ok=True)
            rodem_scene(d / "scene.toml", pairs, e, spc, duration)
            loops = {"rodem": [], "lammps": []}
            procs = {"rodem": [], "lammps": []}
            for rep in range(a.repeats):
                # Alternating per repeat: a slow spell of the shared machine falls on both codes.
                loop, proc, summ = rodem_run(a.rodem, d / "scene.toml", d / "rodem_out", d / "rodem.log")
                loops["rodem"].append(loop)
                procs["rodem"].append(proc)
                dt, steps_r = summ["time_step"], summ["steps"]
                if rep == 0:
                    st = read_rodem_state(d / "rodem_out" / "final_state.csv")
                    err_r = errors([st[2 * k]["vx"] for k in range(len(pairs))],
                                   [st[2 * k + 1]["vx"] for k in range(len(pairs))], e)
                    lammps_inputs(d, pairs, n, e, dt, steps_r)
                proc = run_timed([a.lmp, "-in", "in.pairs", "-log", "log.lammps", "-screen", "none"], d, d / "lmp.out")
                loops["lammps"].append(loop_time(d / "log.lammps"))
                procs["lammps"].append(proc)
                if rep == 0:
                    du = read_dump(d / "final.dump")
                    err_l = errors([du[2 * k + 1]["vx"] for k in range(len(pairs))],
                                   [du[2 * k + 2]["vx"] for k in range(len(pairs))], e)
            for code, err in (("rodem", err_r), ("lammps", err_l)):
                rows.append(csv_row("binary", f"e={e:g}", code, spc, dt, steps_r, 2 * len(pairs), err[0], err[1],
                                    loops[code], procs[code], "closed form e"))
                log(f"  binary e={e:g} spc={spc:g} dt={dt:.4g} {code}: rms err {err[0]:.3g} (max {err[1]:.3g}), "
                    f"loop {min(loops[code]):.3g} s")
