// SPDX-License-Identifier: MIT
// Walls<Dim>: infinite planes (3D) / lines (2D), and finite convex polygons (3D) / segments (2D),
// and the triangles of meshes, each optionally removed at a given time (a hopper outlet that
// opens) and each optionally moving (a prescribed Motion: conveyor belts, drums, paddles).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "rodem/geometry/facet.hpp"
#include "rodem/mesh/mesh.hpp"
#include "rodem/motion.hpp"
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
    /// The scene's wall this one comes from (a mesh gives one wall per triangle).
    int spec = 0;
    /// A mesh triangle: its mesh's topology and its index there (else null, -1).
    std::shared_ptr<const MeshTopology> mesh;
    int tri = -1;

    /// The prescribed motion, and the geometry at t = 0 that it moves (place()).
    Motion<Dim> motion;
    bool moving = false;
    Vec point0 = Vec::Zero(), normal0 = Vec::Zero();
    std::vector<Vec> vertices0;
    /// A bound on the speed of the wall's surface where bodies can touch it [m/s]; infinite for
    /// a turning plane (its far parts move without bound: every sphere lists it).
    double speed_max = 0.0;

    bool active(double t) const { return t < remove_at; }

    /// Records the geometry as the pose at t = 0 and sets speed_max.
    void set_motion(const Motion<Dim>& m) {
        motion = m;
        moving = m.moving();
        point0 = point, normal0 = normal, vertices0 = vertices;
        double rho = 0.0;
        for (const Vec& v : vertices) rho = std::max(rho, (v - m.center).norm());
        const bool turns = Turn<Dim>::rate(m.angular_velocity) > 0.0;
        speed_max = kind == WallKind::plane && turns ? std::numeric_limits<double>::infinity() : m.speed_bound(rho);
        if (!moving) speed_max = 0.0;
    }
    /// Moves the geometry to its pose at time t [s] (from the pose at t = 0: nothing drifts).
    void place(double t) {
        if (moving) place(motion.rotation(t), motion.center_at(t));
    }
    /// The same with the motion's rotation and centre at t (shared by a mesh's triangles).
    template <class Mat>
    void place(const Mat& r, const Vec& c) {
        auto at = [&](const Vec& x0) { return Vec(c + r * (x0 - motion.center)); };
        point = at(point0);
        normal = r * normal0;
        for (std::size_t k = 0; k < vertices.size(); ++k) vertices[k] = at(vertices0[k]);
    }
    /// The velocity of the wall's surface at the point c [m/s] at time t (zero standing still).
    Vec surface_velocity(const Vec& c, double t) const { return moving ? motion.velocity_at(c, t) : Vec::Zero(); }
    /// Whether every sphere lists this wall (a turning plane: see speed_max).
    bool unbounded() const { return speed_max == std::numeric_limits<double>::infinity(); }

    /// Whether a sphere centred at x is left to a coplanar neighbour: x lies strictly beyond a
    /// shared edge (on the neighbour's side) and this wall's closest point is on that edge.
    /// Without it a sphere near the seam of two tiles touches both, the face of one and the
    /// edge of the other, both pushing it: nearly twice the force of one flat wall. `walls`
    /// are indexed by id; a neighbour removed at time t takes no contact over.
    template <class Walls>
    bool defers(const Vec& x, const Walls& walls, double t) const {
        if (mesh) return mesh_defers(x, walls, t);
        for (const Seam& sm : seams) {
            if (!walls[sm.wall].active(t)) continue;
            // beyond > 0: on the neighbour's side; exactly on the seam, the higher id defers.
            auto past = [&](double beyond) { return beyond > 0.0 || (beyond == 0.0 && sm.wall < id); };
            if (Facet<Dim>::beyond_seam(*this, sm, x, past)) return true;
        }
        return false;
    }

    /// A mesh triangle's share of the contacts of a sphere at x: its closest point q is kept
    /// unless q lies on an edge or vertex (within the mesh's tolerance) that another active
    /// triangle holding it reaches closer (then q is no local minimum of the distance to the
    /// mesh: that triangle's contact is the one), or reaches at the same point and has a lower
    /// id (one contact per point). So a flat mesh pushes as a plane and a convex edge or corner
    /// pushes once.
    template <class Walls>
    bool mesh_defers(const Vec& x, const Walls& walls, double t) const {
        const MeshTopology& m = *mesh;
        const Vec q = closest_point(x);
        auto other = [&](int o) {  // 1: defer, 0: same point with a higher id, -1: not there
            const auto& w = walls[m.first_wall + o];
            if (!w.active(t)) return -1;
            if ((w.closest_point(x) - q).squaredNorm() > m.tol * m.tol) return 1;
            return w.id < id ? 1 : 0;
        };
        const auto& tv = m.triangles[tri];
        for (int k = 0; k < 3; ++k)
            if ((q - vertices[k]).squaredNorm() <= m.tol * m.tol) {
                const int v = tv[k];
                for (int e = m.fan_first[v]; e < m.fan_first[v + 1]; ++e)
                    if (m.fan[e] != tri && other(m.fan[e]) == 1) return true;
                return false;
            }
        for (int k = 0; k < 3; ++k) {
            const Vec& a = vertices[k];
            const Vec ab = vertices[(k + 1) % 3] - a;
            const Vec off = (q - a) - ((q - a).dot(ab) / ab.squaredNorm()) * ab;
            if (off.squaredNorm() > m.tol * m.tol) continue;
            const int o = m.edge_neighbor[tri][k];
            return o >= 0 && other(o) == 1;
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
        if (w.kind != WallKind::facet || w.mesh) continue;
        for (const auto& o : walls) {
            if (o.id == w.id || o.kind != WallKind::facet || o.mesh || !w.motion.same_as(o.motion)) continue;
            if (std::abs(std::abs(w.normal.dot(o.normal)) - 1.0) > tol) continue;
            Facet<Dim>::add_seams(w, o, tol);
        }
        w.has_seam = !w.seams.empty();
    }
    // Mesh triangles: the mesh's own neighbours and coplanar patches.
    for (auto& w : walls)
        if (w.mesh) w.has_seam = true;
    // Floors: tiles joined through seams, named by their lowest id (walls are indexed by id).
    for (auto& w : walls) w.floor = w.mesh ? w.mesh->first_wall + w.mesh->patch[w.tri] : w.id;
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
