"""Case (a): the paper's drop-and-bounce (docs/model.md, closed-form check 1), many rods at once:
rodem against LAMMPS (fix rigid/small) and LIGGGHTS (fix multisphere).

The paper's rod (d = 1 mm, N = 21, s = 0.5 mm, density 2500, k_n = 2e5 N/m, e = 0.8, mu = 0) shot
at a plane wall at V- = 2 m/s, no gravity, at the angles `betas`, the lowest sphere a random
0-20 um above the wall (the impact starts at a random phase of the step). Rods are 12 mm apart
(longer than a rod), so no two touch. The observable is the rebound V+ of each rod's centre of
mass, its error |V+ - V+_ref(beta)| / V-. Reference: each code's own dt -> 0 limit per angle,
Richardson-extrapolated from runs `ref_factor`/2 and `ref_factor` times finer than the sweep's
finest step with the code's formal order (2 for rodem, 1 for the midpoint force): the closed form (Eq. 2/3) is that of
a rigid impulse, which a finite stiffness misses (the rod turns during the contact), and LAMMPS's
and LIGGGHTS's damping is tuned for the body mass, not the contact's effective mass, so their
limits differ from it by design; each code's limit is compared with Eq. 2/3 in the log and in
error_cost_drop_limits.csv."""
import math
import random
import statistics
from pathlib import Path

from common import (csv_row, gamma_per_mass, loop_time, read_dump, read_rodem_state, rms, rodem_run,
                    run_timed, write_atomic)

D, N, S, RHO, K_N, E, V = 1e-3, 21, 0.5e-3, 2500.0, 2.0e5, 0.8, 2.0
R, L = 0.5 * D, (N - 1) * S
PITCH = 12e-3     # m between rods (> L + d = 11 mm)
G_MAX = 20e-6     # m: largest starting gap
# LIGGGHTS places a template by its bounding sphere, whose centre is not exactly the rod's centre
# of mass: rods placed at rodem's heights start overlapping the wall by up to a few um (and rebound
# faster than e V-, whatever the step). Its rods start this much higher; the duration covers it.
LIGGGHTS_MARGIN = 0.1e-3
DURATION = (G_MAX + LIGGGHTS_MARGIN) / V + 1.0e-4
# Steps per contact of this case count the end-on impact's contact time, pi sqrt(M / k_n) with the
# rod's exact union mass (docs/model.md): rodem's automatic step counts the shortest contact the
# rod can make (lying flat on the wall: 21 springs at once), 10 times shorter, which no impact
# of the sweep (beta <= 80 deg) makes. rodem runs with --allow-unstable where the step is above
# that limit.
MASS = RHO * math.pi * ((N - 1) * (R * R * S - S ** 3 / 12.0) + 4.0 / 3.0 * R ** 3)
T_END_ON = math.pi * math.sqrt(MASS / K_N)


def layout(rods, betas, seed):
    n = math.ceil(math.sqrt(rods))
    rng = random.Random(seed)
    out = []
    for k in range(rods):
        b = math.radians(betas[k % len(betas)])
        z = R + rng.uniform(0.0, G_MAX) + 0.5 * L * math.cos(b)
        out.append((betas[k % len(betas)], (PITCH * (k % n), PITCH * (k // n), z), (math.sin(b), 0.0, math.cos(b))))
    return out


def rodem_scene(path, rods, spc):
    head = f"""[simulation]
dimension = 3
duration = {DURATION!r}
time_step = {T_END_ON / spc!r}
gravity = [0.0, 0.0, 0.0]

[output]
directory = "out"

[[material]]
name = "glass"
density = {RHO!r}
contact = "linear"
stiffness = {K_N!r}
restitution = {E!r}
friction = 0.0

[[wall]]
type = "plane"
material = "glass"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
"""
    body = [f'[[rod]]\nmaterial = "glass"\nmodel = "superposed"\ndiameter = {D!r}\nspheres = {N}\nspacing = {S!r}\n'
            f'position = [{x!r}, {y!r}, {z!r}]\naxis = [{ax!r}, {ay!r}, {az!r}]\nvelocity = [0.0, 0.0, {-V!r}]\n'
            for _, (x, y, z), (ax, ay, az) in rods]
    Path(path).write_text(head + "\n".join(body))


def lammps_inputs(folder, rods, mass, dt, steps):
    """Each rod a rigid/small body of N atoms (its molecule), the density scaled so that the body's
    mass (LAMMPS sums the spheres) is rodem's exact union mass."""
    rho = mass / (N * math.pi / 6.0 * D ** 3)
    atoms, vels = [], []
    for k, (_, (x, y, z), (ax, ay, az)) in enumerate(rods):
        for i in range(N):
            u = (i - (N - 1) / 2) * S
            j = k * N + i + 1
            atoms.append(f"{j} 1 {x + u * ax!r} {y + u * ay!r} {z + u * az!r} {D!r} {rho!r} {k + 1}")
            vels.append(f"{j} 0 0 {-V!r} 0 0 0")
    n = math.ceil(math.sqrt(len(rods)))
    Path(folder, "data.rods").write_text(
        f"drop and bounce\n\n{len(atoms)} atoms\n1 atom types\n\n-0.01 {PITCH * n + 0.01!r} xlo xhi\n"
        f"-0.01 {PITCH * n + 0.01!r} ylo yhi\n-0.001 0.03 zlo zhi\n\nAtoms # hybrid\n\n" + "\n".join(atoms)
        + "\n\nVelocities\n\n" + "\n".join(vels) + "\n")
    g_wall = gamma_per_mass(K_N, mass, E)            # the wall's m_eff is the body's mass
    g_pair = gamma_per_mass(K_N, mass / 2.0, E)      # (rods never touch here)
    Path(folder, "in.rods").write_text(f"""units si
atom_style hybrid sphere molecular
boundary f f f
newton off
comm_modify vel yes cutoff {L + 2 * D!r}
read_data data.rods
pair_style gran/hooke/history {K_N!r} NULL {g_pair!r} NULL 0.0 0
pair_coeff * *
neighbor 0.0002 bin
neigh_modify delay 0 every 1 check yes exclude molecule/intra all
timestep {dt!r}
fix rods all rigid/small molecule
fix wall all wall/gran hooke/history {K_N!r} NULL {g_wall!r} NULL 0.0 0 zplane 0.0 NULL
thermo_style custom step cpu
thermo 0
run {steps}
write_dump all custom final.dump id mol vz modify sort id format float %.17g
""")


def liggghts_inputs(folder, rods, betas, mass, dt, steps, seed):
    """Each angle poured by its own insert/pack into a strip of its own (random centres, the same
    orientation for all), the template along z (bench/silo/README.md: a tilted template gets a wrong
    inertia); pairs between spheres excluded (rods never touch here; LIGGGHTS's multisphere
    excludes a body's own pairs itself)."""
    Path(folder, "rod.ms").write_text("".join(f"0.0 0.0 {(i - (N - 1) / 2) * S!r} {R!r}\n" for i in range(N)))
    per = math.ceil(len(rods) / len(betas))
    side = PITCH * math.ceil(math.sqrt(per))
    z_lo = min(R + 0.5 * L * math.cos(math.radians(b)) for b in betas)
    g_wall = gamma_per_mass(K_N, mass, E)
    # LIGGGHTS wants primes above 10000 as seeds.
    primes = [q for q in range(10000 + seed, 10000 + seed + 400 * len(betas)) if all(q % f for f in range(2, 200))]
    ins = []
    for i, b in enumerate(betas):
        n_b = sum(1 for r in rods if r[0] == b)
        h = math.radians(b) / 2.0
        zc = R + 0.5 * L * math.cos(math.radians(b)) + LIGGGHTS_MARGIN
        ins.append(f"region r{i} block {i * side!r} {(i + 1) * side - PITCH!r} 0.0 {side - PITCH!r} "
                   f"{zc!r} {zc + G_MAX!r} units box\n"
                   f"fix i{i} all insert/pack seed {primes[i]} distributiontemplate pdd insert_every once "
                   f"overlapcheck yes all_in no vel constant 0.0 0.0 {-V!r} orientation constant {math.cos(h)!r} 0.0 "
                   f"{math.sin(h)!r} 0.0 region r{i} particles_in_region {n_b}\n")
    Path(folder, "in.rods").write_text(f"""atom_style sphere
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.01 {len(betas) * side + 0.01!r} -0.01 {side + 0.01!r} {z_lo - 0.012!r} 0.03 units box
create_box 1 domain
neighbor 0.0002 bin
neigh_modify delay 0
# hooke/stiffness: k_n, k_t given; the damping force gamma_n m_eff v_n, as in LAMMPS gran/hooke
fix m1 all property/global kn peratomtypepair 1 {K_N!r}
fix m2 all property/global kt peratomtypepair 1 {2.0 / 7.0 * K_N!r}
fix m3 all property/global gamman peratomtypepair 1 {g_wall!r}
fix m4 all property/global gammat peratomtypepair 1 0.0
fix m5 all property/global coefficientFriction peratomtypepair 1 0.0
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep {dt!r}
fix wall all wall/gran model hooke/stiffness tangential history primitive type 1 zplane 0.0
fix pts all particletemplate/multisphere 15485863 atom_type 1 density constant {RHO!r} nspheres {N} ntry 1000000 spheres file rod.ms scale 1.0 type 1
fix pdd all particledistribution/discrete 32452843 1 pts 1.0
fix ms all multisphere
neigh_modify exclude type 1 1
{"".join(ins)}run 1
run {steps - 1}
write_dump all custom final.dump id x vz modify sort id format "%d %.17g %.17g"
""")
    return side


def eq23(beta, mass, inertia):
    """Eq. 2/3 (rigid impulse), rebound upwards positive."""
    a = 0.5 * L * math.sin(math.radians(beta))
    omega = mass * a * (1.0 + E) * V / (inertia + mass * a * a)
    return E * V - a * omega


def rebounds(a, d, code, rods, side):
    """V+ of every rod, as (beta, V+) pairs."""
    if code == "rodem":
        st = read_rodem_state(d / "rodem_out" / "final_state.csv")
        return [(rods[k][0], st[k]["vz"]) for k in range(len(rods))]
    du = read_dump(d / f"{code}.dump")
    if code == "lammps":
        by = {}
        for row in du.values():
            by.setdefault(int(row["mol"]), []).append(row["vz"])
        return [(rods[m - 1][0], statistics.fmean(v)) for m, v in sorted(by.items())]
    # LIGGGHTS: a body's spheres have consecutive ids; its strip (x, unchanged by a frictionless
    # wall) gives its angle. The centre of mass moves with the mean of its spheres (a symmetric rod).
    ids = sorted(du)
    if len(ids) != N * len(rods):
        raise RuntimeError(f"liggghts inserted {len(ids) // N} rods of {len(rods)}")
    out = []
    for k in range(len(rods)):
        rows = [du[i] for i in ids[N * k:N * (k + 1)]]
        x = statistics.fmean(r["x"] for r in rows)
        out.append((a.betas[int(x // side)], statistics.fmean(r["vz"] for r in rows)))
    return out


def limits(levels, formal):
    """Per angle: the limit of the mean V+ from the two finest levels (steps halving), Richardson
    with the code's formal order (rodem 2, the midpoint force 1); the order the last three levels
    show is returned beside it."""
    ref, order = {}, {}
    for b in sorted({bb for bb, _ in levels[-1]}):
        f1, f2, f3 = (statistics.fmean(v for bb, v in lv if bb == b) for lv in levels[-3:])
        ref[b] = f3 + (f3 - f2) / (2.0 ** formal - 1.0)
        order[b] = math.log2(abs(f1 - f2) / abs(f2 - f3)) if abs(f2 - f3) > 0 and abs(f1 - f2) > 0 else float("nan")
    return ref, order


def run_code(a, d, code):
    if code == "lammps":
        proc = run_timed([a.lmp, "-in", "in.rods", "-log", "log.lammps", "-screen", "none"], d / "lammps", d / "lmp.out")
        (d / "lammps" / "final.dump").replace(d / "lammps.dump")
        return loop_time(d / "lammps" / "log.lammps"), proc
    proc = run_timed([a.liggghts, "-in", "in.rods", "-log", "log.liggghts", "-screen", "/dev/null"], d / "liggghts",
                     d / "liggghts.out")
    (d / "liggghts" / "final.dump").replace(d / "liggghts.dump")
    return loop_time(d / "liggghts" / "log.liggghts"), proc


def run(a, work, rows, log):
    rods = layout(a.rods, a.betas, a.seed)
    finest = max(a.drop_spc)
    ref_spc = [finest * a.ref_factor / 2.0, finest * a.ref_factor]
    results = {c: {} for c in ("rodem", "lammps", "liggghts")}
    timing = {}
    side = None
    for spc in list(a.drop_spc) + ref_spc:
        reps = a.repeats if spc in a.drop_spc else 1
        d = Path(work) / f"drop_spc{spc:g}"
        for sub in ("lammps", "liggghts"):
            (d / sub).mkdir(parents=True, exist_ok=True)
        rodem_scene(d / "scene.toml", rods, spc)
        loops = {c: [] for c in results}
        procs = {c: [] for c in results}
        for rep in range(reps):
            loop, proc, summ = rodem_run(a.rodem, d / "scene.toml", d / "rodem_out", d / "rodem.log",
                                         extra=["--allow-unstable"])
            loops["rodem"].append(loop)
            procs["rodem"].append(proc)
            dt, steps = summ["time_step"], summ["steps"]
            mass, inertia = summ["bodies"][0]["mass"], summ["bodies"][0]["inertia_perp"]
            if rep == 0:
                lammps_inputs(d / "lammps", rods, mass, dt, steps)
                side = liggghts_inputs(d / "liggghts", rods, a.betas, mass, dt, steps, a.seed)
                results["rodem"][spc] = rebounds(a, d, "rodem", rods, side)
            for code in ("lammps", "liggghts"):
                loop, proc = run_code(a, d, code)
                loops[code].append(loop)
                procs[code].append(proc)
                if rep == 0:
                    results[code][spc] = rebounds(a, d, code, rods, side)
        timing[spc] = (dt, steps, loops, procs)
        log(f"  drop spc={spc:g} dt={dt:.4g} steps={steps}: loop " +
            ", ".join(f"{c} {min(v):.3g} s" for c, v in loops.items()))
    lim_lines = ["code,beta_deg,v_plus_limit,observed_order,v_plus_finest_sweep,v_plus_eq23"]
    for code, res in results.items():
        ref, order = limits([res[s] for s in [finest] + ref_spc], 2.0 if code == "rodem" else 1.0)
        for b in a.betas:
            lim_lines.append(f"{code},{b:g},{ref[b]:.8g},{order[b]:.3g},"
                             f"{statistics.fmean(v for bb, v in res[finest] if bb == b):.8g},"
                             f"{eq23(b, mass, inertia):.8g}")
        for spc in a.drop_spc:
            dt, steps, loops, procs = timing[spc]
            errs = [(v - ref[b]) / V for b, v in res[spc]]
            rows.append(csv_row("drop", "paper rod", code, spc, dt, steps, len(rods), rms(errs),
                                max(abs(x) for x in errs), loops[code], procs[code], "own dt->0 limit (Richardson)"))
            log(f"  drop {code} spc={spc:g}: rms err {rms(errs):.3g}")
    write_atomic(Path(a.out) / "error_cost_drop_limits.csv", "\n".join(lim_lines) + "\n")
