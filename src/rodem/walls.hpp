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

    /// The point of the core segment P0 + s u (a capsule's axis) closest to the wall; `tie` is
    /// the distance variation under which a core lying flat touches at its middle.
    Vec core_point(const Vec& p0, const Vec& u, double tie) const {
        if (kind == plane) return geometry::segment_plane_point(p0, u, point, normal, tie);
        if constexpr (Dim == 2) {
            Vec c_core, c_wall;
            geometry::segment_contact(p0, u, vertices[0], Vec(vertices[1] - vertices[0]), tie, c_core, c_wall);
            return c_core;
        } else {
            // Candidates: the core's point nearest the polygon's plane, and its closest points to
            // each edge; the nearest to the polygon wins.
            Vec best = geometry::segment_plane_point(p0, u, point, normal, tie);
            double best_d2 = (best - closest_point(best)).squaredNorm();
            const std::size_t n = vertices.size();
            for (std::size_t k = 0; k < n; ++k) {
                Vec c_core, c_edge;
                geometry::segment_contact(p0, u, vertices[k], Vec(vertices[(k + 1) % n] - vertices[k]), tie, c_core,
                                          c_edge);
                const double d2 = (c_core - closest_point(c_core)).squaredNorm();
                if (d2 < best_d2) best_d2 = d2, best = c_core;
            }
            return best;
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
