// SPDX-License-Identifier: MIT
// Walls<Dim>: infinite planes (3D) / lines (2D), and finite convex polygons (3D) / segments (2D),
// each optionally removed at a given time (a hopper outlet that opens).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "rodem/geometry/facet.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Wall {
    using Vec = typename Space<Dim>::Vec;
    WallKind kind = WallKind::plane;
    Vec point = Vec::Zero();   ///< a point on the plane/line
    Vec normal = Vec::Zero();  ///< unit normal; a plane pushes spheres towards +normal
    std::vector<Vec> vertices;  ///< polygon/segment vertices (convex, planar, in order)
    int material = 0;
    double remove_at = std::numeric_limits<double>::infinity();  ///< [s]
    int id = 0;
    /// A stretch of this wall's boundary shared with a coplanar tile on its far side (3D: edge
    /// `edge` from vertex edge to edge + 1, parameters [u0, u1] of it; 2D: the end `edge`).
    struct Seam {
        int edge, wall;
        double u0, u1;
    };
    std::vector<Seam> seams;
    bool has_seam = false;
    /// The lowest id among the coplanar tiles joined to this wall by seams (mark_seams), -1
    /// before: the tiles of one floor push a body as one compound contact.
    int floor = -1;
    int floor_id() const { return floor >= 0 ? floor : id; }

    bool active(double t) const { return t < remove_at; }

    /// Whether a sphere centred at x is left to a coplanar neighbour: x lies strictly beyond a
    /// shared edge (on the neighbour's side) and this wall's closest point is on that edge.
    /// Without it a sphere near the seam of two tiles touches both, the face of one and the
    /// edge of the other, both pushing it: nearly twice the force of one flat wall. `walls`
    /// are indexed by id; a neighbour removed at time t takes no contact over.
    template <class Walls>
    bool defers(const Vec& x, const Walls& walls, double t) const {
        for (const Seam& sm : seams) {
            if (!walls[sm.wall].active(t)) continue;
            // beyond > 0: on the neighbour's side; exactly on the seam, the higher id defers.
            auto past = [&](double beyond) { return beyond > 0.0 || (beyond == 0.0 && sm.wall < id); };
            if (Facet<Dim>::beyond_seam(*this, sm, x, past)) return true;
        }
        return false;
    }

    /// Closest point of the wall to x. For a plane the sphere is always on the +normal side
    /// (a sphere that crossed is pushed back); finite walls push from either side.
    Vec closest_point(const Vec& x) const {
        if (kind == WallKind::plane) return x - (x - point).dot(normal) * normal;
        return Facet<Dim>::closest_point(*this, x);
    }

    /// Points of the core segment P0 + s u (a capsule's axis) where the capsule touches the
    /// wall: both ends for a plane (its lowest point is always at an end cap, or all along it),
    /// the segment rule for 2D segments, and for polygons both ends when they lie over the face,
    /// else the core's closest point to an edge. Returns how many (1 or 2).
    int core_points(const Vec& p0, const Vec& u, Vec c[2]) const {
        if (kind == WallKind::plane) {
            c[0] = p0, c[1] = p0 + u;
            return 2;
        }
        return Facet<Dim>::core_points(*this, p0, u, c);
    }

    /// Largest overlap [m] with the wall of a capsule of radius r whose core is P0 + s u, at the
    /// core points where the force pass finds its contacts (core_points).
    double core_overlap(const Vec& p0, const Vec& u, double r) const {
        Vec c[2], n;
        const int m = core_points(p0, u, c);
        double o = -std::numeric_limits<double>::infinity();
        for (int k = 0; k < m; ++k) o = std::max(o, overlap(c[k], r, n));
        return o;
    }

    /// Overlap [m] of a sphere of radius r at x and the unit normal pointing from the wall to the
    /// sphere.
    double overlap(const Vec& x, double r, Vec& n) const {
        if (kind == WallKind::plane) {
            n = normal;
            return r - (x - point).dot(normal);
        }
        const Vec q = closest_point(x);
        const Vec dx = x - q;
        const double dist = dx.norm();
        n = dist > 0.0 ? Vec(dx / dist) : normal;
        return r - dist;
    }
};

/// Finds the seams of coplanar tiles (see Wall::defers): two finite walls in one plane (line,
/// 2D) whose boundaries share a stretch (3D: collinear, overlapping edges; 2D: an end) with the
/// tiles on either side of it. Lengths are compared relative to the edge.
template <int Dim>
void mark_seams(std::vector<Wall<Dim>>& walls) {
    constexpr double tol = 1e-9;
    for (auto& w : walls) {
        w.seams.clear();
        if (w.kind != WallKind::facet) continue;
        for (const auto& o : walls) {
            if (o.id == w.id || o.kind != WallKind::facet) continue;
            if (std::abs(std::abs(w.normal.dot(o.normal)) - 1.0) > tol) continue;
            Facet<Dim>::add_seams(w, o, tol);
        }
        w.has_seam = !w.seams.empty();
    }
    // Floors: tiles joined through seams, named by their lowest id (walls are indexed by id).
    for (auto& w : walls) w.floor = w.id;
    for (bool changed = true; changed;) {
        changed = false;
        for (auto& w : walls)
            for (const auto& sm : w.seams) {
                const int f = std::min(w.floor, walls[sm.wall].floor);
                if (f < w.floor || f < walls[sm.wall].floor) changed = true;
                w.floor = walls[sm.wall].floor = f;
            }
    }
}

}  // namespace rodem
