#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""chute_gaps: how close the LAMMPS chute's listed pairs are to touching (docs/performance.md,
"What was tried for speed": what an inner neighbour list of a thinner skin would keep).

Reads a LAMMPS `data.chute` (atom_style sphere: id type diameter density x y z ...; periodic in x
and y) and counts the sphere pairs whose centre distance is below d (1 + gap) for a few gaps, up to
the benchmark's list cutoff d + skin = 1.1 d.

    python3 bench/chute_gaps.py [bench/lammps_chute/data.chute]   # a .gz file is read as well
"""
import gzip
import math
import sys
from collections import defaultdict

GAPS = (0.0, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1)


def read_data(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        lines = f.read().split("\n")
    box = {}
    for line in lines[:20]:
        parts = line.split()
        if len(parts) == 4 and parts[2].endswith("lo") and parts[3].endswith("hi"):
            box[parts[2][0]] = (float(parts[0]), float(parts[1]))
    n = int(next(line.split()[0] for line in lines if line.strip().endswith("atoms")))
    start = lines.index("Atoms") + 2
    atoms = []
    for line in lines[start:start + n]:
        f = line.split()
        atoms.append((float(f[2]), float(f[4]), float(f[5]), float(f[6])))
    return box, atoms


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "bench/lammps_chute/data.chute.gz"
    box, atoms = read_data(path)
    lx = box["x"][1] - box["x"][0]
    ly = box["y"][1] - box["y"][0]
    d = max(a[0] for a in atoms)
    cut = d * (1.0 + GAPS[-1])
    nx, ny = max(3, int(lx / cut)), max(3, int(ly / cut))
    cells = defaultdict(list)
    for k, (_, x, y, z) in enumerate(atoms):
        cells[(int((x - box["x"][0]) / lx * nx) % nx, int((y - box["y"][0]) / ly * ny) % ny, int(z // cut))].append(k)
    dist = []
    for (cx, cy, cz), members in cells.items():
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    other = cells.get(((cx + dx) % nx, (cy + dy) % ny, cz + dz), ())
                    for i in members:
                        for j in other:
                            if j <= i:
                                continue
                            ex = atoms[j][1] - atoms[i][1]
                            ex -= lx * round(ex / lx)
                            ey = atoms[j][2] - atoms[i][2]
                            ey -= ly * round(ey / ly)
                            ez = atoms[j][3] - atoms[i][3]
                            r = math.sqrt(ex * ex + ey * ey + ez * ez)
                            if r < cut:
                                dist.append(r / (0.5 * (atoms[i][0] + atoms[j][0])))
    total = len(dist)
    print(f"{path}: {len(atoms)} spheres, {total} pairs within {cut / d:g} d")
    for g in GAPS:
        k = sum(1 for r in dist if r < 1.0 + g)
        print(f"  centre distance < {1.0 + g:g} d: {k} pairs ({100.0 * k / total:.0f} %)")


if __name__ == "__main__":
    main()
