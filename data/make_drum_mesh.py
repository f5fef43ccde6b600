#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes data/drum.stl: a closed cylinder (a drum) of radius 25 mm and length 12 mm about the y
axis through the origin, in mm, its side cut into N quads (two triangles each) and its end caps
into fans of N triangles. Usage: make_drum_mesh.py [OUT] [N] [RADIUS_MM] [LENGTH_MM]."""
import math
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "data/drum.stl"
n = int(sys.argv[2]) if len(sys.argv) > 2 else 64
radius = float(sys.argv[3]) if len(sys.argv) > 3 else 25.0
length = float(sys.argv[4]) if len(sys.argv) > 4 else 12.0

ring = [(radius * math.cos(2 * math.pi * k / n), radius * math.sin(2 * math.pi * k / n)) for k in range(n)]
y0, y1 = -0.5 * length, 0.5 * length
tris = []
for k in range(n):
    (xa, za), (xb, zb) = ring[k], ring[(k + 1) % n]
    a0, b0, a1, b1 = (xa, y0, za), (xb, y0, zb), (xa, y1, za), (xb, y1, zb)
    tris += [(a0, b0, b1), (a0, b1, a1)]
    tris += [((0.0, y0, 0.0), b0, a0), ((0.0, y1, 0.0), a1, b1)]
with open(out, "w") as f:
    f.write("solid drum\n")
    for t in tris:
        f.write(" facet normal 0 0 0\n  outer loop\n")
        for v in t:
            f.write("   vertex {:.9g} {:.9g} {:.9g}\n".format(*v))
        f.write("  endloop\n endfacet\n")
    f.write("endsolid drum\n")
