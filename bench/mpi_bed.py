#!/usr/bin/env python3
"""A bed of rods for bench/bench_mpi.sh: N_RODS rods of SPHERES overlapping spheres (d = 1 mm,
spacing 0.5 mm) on a jittered lattice in a box with a floor and four side walls, lying flat at
random angles in layers a hair apart (so that the bed is in contact within a few steps),
settling under gravity at a fixed time step.
    bench/mpi_bed.py N_RODS SPHERES OUT.toml"""
import math
import random
import sys

n_rods, spheres, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
length = 0.5e-3 * (spheres - 1) + 1e-3  # m: tip to tip
pitch = length * 1.02                    # lattice spacing along x and y: rods of a layer never overlap
nx = max(1, int(round(math.sqrt(n_rods / 4.0))))
ny, nz = nx, math.ceil(n_rods / (nx * nx))
lx, ly = nx * pitch, ny * pitch
rng = random.Random(7)
rows = [f"""# {n_rods} rods of {spheres} spheres settling in a box (bench/bench_mpi.sh; made by bench/mpi_bed.py).
[simulation]
dimension = 3
duration = 1.0e-3
time_step = 2.0e-6
gravity = [0.0, 0.0, -9.81]

[[material]]
name = "glass"
density = 2500.0
contact = "linear"
stiffness = 2.0e3
restitution = 0.5
friction = 0.3
"""]
for k in range(n_rods):
    i, j, h = k % nx, (k // nx) % ny, k // (nx * ny)
    x = (i + 0.5) * pitch + rng.uniform(-0.004, 0.004) * pitch
    y = (j + 0.5) * pitch + rng.uniform(-0.004, 0.004) * pitch
    z = 0.501e-3 + h * 1.001e-3
    phi = rng.uniform(0.0, 2.0 * math.pi)
    tilt = 0.0
    a = (math.cos(phi) * math.cos(tilt), math.sin(phi) * math.cos(tilt), math.sin(tilt))
    rows.append(f"""[[rod]]
material = "glass"
diameter = 1.0e-3
spheres = {spheres}
spacing = 0.5e-3
position = [{x:.7g}, {y:.7g}, {z:.7g}]
axis = [{a[0]:.7g}, {a[1]:.7g}, {a[2]:.7g}]
""")
for point, normal in [((0, 0, 0), (0, 0, 1)), ((0, 0, 0), (1, 0, 0)), ((lx, 0, 0), (-1, 0, 0)),
                      ((0, 0, 0), (0, 1, 0)), ((0, ly, 0), (0, -1, 0))]:
    rows.append(f"""[[wall]]
type = "plane"
material = "glass"
point = [{point[0]:.7g}, {point[1]:.7g}, {point[2]:.7g}]
normal = [{normal[0]}, {normal[1]}, {normal[2]}]
""")
with open(out, "w") as f:
    f.write("\n".join(rows))
