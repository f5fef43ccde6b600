#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes the LIGGGHTS geometry of the rod silo side-by-side from the same numbers as
bench/silo/silo.toml (kept in step by hand; both are short):

  rod11.ms      multisphere template: 11 spheres of r = 0.5 mm, 0.5 mm apart, ALONG THE z AXIS
                (LIGGGHTS 3.8's Monte Carlo inertia of a template written tilted comes out
                wrong; insertion rotates it), centred on the origin, no comment lines (a comment
                line in the sphere file crashes Debian's LIGGGHTS 3.8 with -screen none).
  bottom.stl    the flat bottom at z = 0 with the 18 mm square outlet: 8 rectangles (a conforming
                mesh), 16 triangles.
The plate closing the outlet is a wall/gran primitive zplane in in.silo (Debian's 3.8 takes one
mesh wall fix only); `-screen none` also crashes 3.8 while it reads an STL file (it prints to the
missing screen), so run it with -screen /dev/null.

  python3 bench/silo/make_silo.py [OUTDIR]      # default: the folder of this script
"""
import os
import sys

# Geometry [m]: keep in step with silo.toml.
HALF_WIDTH = 0.018        # silo: 36 mm square, side walls at x, y = +-18 mm
HALF_OUTLET = 0.009       # outlet: 18 mm square, centred
N_SPHERES, RADIUS, SPACING = 11, 0.0005, 0.0005


def template():
    z0 = -0.5 * (N_SPHERES - 1) * SPACING
    return "".join(f"0 0 {z0 + k * SPACING:.6g} {RADIUS:g}\n" for k in range(N_SPHERES))


def stl(name, rects, z):
    """ASCII STL of axis-aligned rectangles (x0, x1, y0, y1) in the plane z, normals +z."""
    out = [f"solid {name}"]
    for x0, x1, y0, y1 in rects:
        for tri in (((x0, y0), (x1, y0), (x1, y1)), ((x0, y0), (x1, y1), (x0, y1))):
            out.append("  facet normal 0 0 1")
            out.append("    outer loop")
            out += [f"      vertex {x:.6g} {y:.6g} {z:.6g}" for x, y in tri]
            out.append("    endloop")
            out.append("  endfacet")
    out.append(f"endsolid {name}")
    return "\n".join(out) + "\n"


def bottom_rects():
    """The 3 x 3 grid of cells on x, y in {-a, -h, h, a} less the centre (the outlet): a conforming
    mesh (every edge shared by exactly two triangles end to end, no T-junctions), which LIGGGHTS
    needs to treat the seams as flat."""
    a, h = HALF_WIDTH, HALF_OUTLET
    g = (-a, -h, h, a)
    return [(g[i], g[i + 1], g[j], g[j + 1]) for j in range(3) for i in range(3) if (i, j) != (1, 1)]


def write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(out, exist_ok=True)
    write(os.path.join(out, "rod11.ms"), template())
    write(os.path.join(out, "bottom.stl"), stl("bottom", bottom_rects(), 0.0))


if __name__ == "__main__":
    main()
