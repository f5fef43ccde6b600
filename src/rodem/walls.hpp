// SPDX-License-Identifier: MIT
// Walls<Dim>: infinite planes (3D) / lines (2D), and finite convex polygons (3D) / segments (2D),
// each optionally removed at a given time (a hopper outlet that opens). SPEC §1.
#pragma once
#include <cmath>
#include <limits>
#include <vector>

#include "rodem/geometry/segment.hpp"
#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Wall {
    using Vec = typename Space<Dim>::Vec;
    enum Kind { plane, polygon };  ///< polygon in 3D, segment in 2D
    Kind kind = plane;
    Vec point = Vec::Zero();   ///< a point on the plane/line
    Vec normal = Vec::Zero();  ///< unit normal; a plane pushes spheres towards +normal
    std::vector<Vec> vertices;  ///< polygon/segment vertices (convex, planar, in order)
    int material = 0;
    double remove_at = std::numeric_limits<double>::infinity();  ///< [s]
    int id = 0;

    bool active(double t) const { return t < remove_at; }

    /// Closest point of the wall to x. For a plane the sphere is always on the +normal side
    /// (a sphere that crossed is pushed back); finite walls push from either side.
    Vec closest_point(const Vec& x) const {
        if (kind == plane) return x - (x - point).dot(normal) * normal;
        if constexpr (Dim == 2) {
            const Vec ab = vertices[1] - vertices[0];
            const double t = std::clamp((x - vertices[0]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
            return vertices[0] + t * ab;
        } else {
            const Vec p = x - (x - point).dot(normal) * normal;
            bool inside = true;
            const std::size_t n = vertices.size();
            for (std::size_t k = 0; k < n; ++k) {
                const Vec& a = vertices[k];
                const Vec& b = vertices[(k + 1) % n];
                if ((b - a).cross(p - a).dot(normal) < 0.0) {
                    inside = false;
                    break;
                }
            }
            if (inside) return p;
            double best = std::numeric_limits<double>::infinity();
            Vec best_q = p;
            for (std::size_t k = 0; k < n; ++k) {
                const Vec& a = vertices[k];
                const Vec& b = vertices[(k + 1) % n];
                const Vec ab = b - a;
                const double t = std::clamp((x - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
                const Vec q = a + t * ab;
                const double d2 = (x - q).squaredNorm();
                if (d2 < best) best = d2, best_q = q;
            }
            return best_q;
        }
    }

    /// Points of the core segment P0 + s u (a capsule's axis) where the capsule touches the
    /// wall: both ends for a plane (its lowest point is always at an end cap, or all along it),
    /// the segment rule for 2D segments, and for polygons both ends when they lie over the face,
    /// else the core's closest point to an edge. Returns how many (1 or 2).
    int core_points(const Vec& p0, const Vec& u, Vec c[2]) const {
        if (kind == plane) {
            c[0] = p0, c[1] = p0 + u;
            return 2;
        }
        if constexpr (Dim == 2) {
            Vec c_wall[2];
            return geometry::segment_contacts(p0, u, vertices[0], Vec(vertices[1] - vertices[0]), c, c_wall);
        } else {
            auto over_face = [&](const Vec& x) {
                const Vec q = closest_point(x);
                return ((x - q) - (x - q).dot(normal) * normal).squaredNorm() < 1e-24;
            };
            if (over_face(p0) && over_face(Vec(p0 + u))) {
                c[0] = p0, c[1] = p0 + u;
                return 2;
            }
            Vec best = over_face(p0) ? p0 : Vec(p0 + u);
            double best_d2 = (best - closest_point(best)).squaredNorm();
            const std::size_t n = vertices.size();
            for (std::size_t k = 0; k < n; ++k) {
                Vec c_core[2], c_edge[2];
                const int m = geometry::segment_contacts(p0, u, vertices[k], Vec(vertices[(k + 1) % n] - vertices[k]),
                                                         c_core, c_edge);
                for (int j = 0; j < m; ++j) {
                    const double d2 = (c_core[j] - closest_point(c_core[j])).squaredNorm();
                    if (d2 < best_d2) best_d2 = d2, best = c_core[j];
                }
            }
            c[0] = best;
            return 1;
        }
    }

    /// Overlap [m] of a sphere of radius r at x and the unit normal pointing from the wall to the
    /// sphere.
    double overlap(const Vec& x, double r, Vec& n) const {
        if (kind == plane) {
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

}  // namespace rodem
