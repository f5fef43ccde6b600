// SPDX-License-Identifier: MIT
// Facet<Dim>: the geometry of a finite wall, the one part of a wall that differs between the
// dimensions: a segment in 2D, a convex planar polygon in 3D. Each function takes the wall
// (vertices in order, a point, the unit normal) and is called by Wall<Dim> (walls.hpp).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "rodem/geometry/segment.hpp"
#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Facet;

/// 2D: the segment from vertices[0] to vertices[1]; its ends are its edges (0 and 1).
template <>
struct Facet<2> {
    using Vec = Space<2>::Vec;

    template <class W>
    static Vec closest_point(const W& w, const Vec& x) {
        const Vec ab = w.vertices[1] - w.vertices[0];
        const double t = std::clamp((x - w.vertices[0]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        return w.vertices[0] + t * ab;
    }
    /// Where a capsule's core P0 + s u touches the segment (1 or 2 points).
    template <class W>
    static int core_points(const W& w, const Vec& p0, const Vec& u, Vec c[2]) {
        Vec c_wall[2];
        return geometry::segment_contacts(p0, u, w.vertices[0], Vec(w.vertices[1] - w.vertices[0]), c, c_wall);
    }
    /// Whether x is left to the tile across seam sm: x lies beyond that end (past(beyond)).
    template <class W, class Seam, class Past>
    static bool beyond_seam(const W& w, const Seam& sm, const Vec& x, Past past) {
        const Vec ab = w.vertices[1] - w.vertices[0];
        const double u = (x - w.vertices[0]).dot(ab) / ab.squaredNorm();
        return past(sm.edge == 0 ? -u : u - 1.0);
    }
    /// The seams of w with the collinear tile o: a shared end with o lying beyond it.
    template <class W>
    static void add_seams(W& w, const W& o, double tol) {
        const Vec ab = w.vertices[1] - w.vertices[0];
        const double len = ab.norm();
        if (std::abs((o.vertices[0] - w.vertices[0]).dot(w.normal)) > tol * len) return;
        for (int k = 0; k < 2; ++k)
            for (int e = 0; e < 2; ++e) {
                if ((w.vertices[k] - o.vertices[e]).norm() > tol * len) continue;
                // The other end of o lies beyond this end: tiles, not overlapping.
                const double u = (o.vertices[1 - e] - w.vertices[0]).dot(ab) / (len * len);
                if (k == 0 ? u < 0.0 : u > 1.0) w.seams.push_back({k, o.id, 0.0, 0.0});
            }
    }
};

/// 3D: the convex polygon of the vertices, in the plane through `point` with unit `normal`;
/// edge k runs from vertex k to vertex k + 1.
template <>
struct Facet<3> {
    using Vec = Space<3>::Vec;

    template <class W>
    static Vec closest_point(const W& w, const Vec& x) {
        const Vec p = x - (x - w.point).dot(w.normal) * w.normal;
        const auto& v = w.vertices;
        const std::size_t n = v.size();
        bool inside = true;
        for (std::size_t k = 0; k < n; ++k)
            if ((v[(k + 1) % n] - v[k]).cross(p - v[k]).dot(w.normal) < 0.0) {
                inside = false;
                break;
            }
        if (inside) return p;
        double best = std::numeric_limits<double>::infinity();
        Vec best_q = p;
        for (std::size_t k = 0; k < n; ++k) {
            const Vec& a = v[k];
            const Vec ab = v[(k + 1) % n] - a;
            const double t = std::clamp((x - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
            const Vec q = a + t * ab;
            const double d2 = (x - q).squaredNorm();
            if (d2 < best) best = d2, best_q = q;
        }
        return best_q;
    }
    /// Both core ends when they lie over the face, else the core's point closest to an edge.
    template <class W>
    static int core_points(const W& w, const Vec& p0, const Vec& u, Vec c[2]) {
        auto over_face = [&](const Vec& x) {
            const Vec q = closest_point(w, x);
            return ((x - q) - (x - q).dot(w.normal) * w.normal).squaredNorm() < 1e-24;
        };
        if (over_face(p0) && over_face(Vec(p0 + u))) {
            c[0] = p0, c[1] = p0 + u;
            return 2;
        }
        Vec best = over_face(p0) ? p0 : Vec(p0 + u);
        double best_d2 = (best - closest_point(w, best)).squaredNorm();
        const std::size_t n = w.vertices.size();
        for (std::size_t k = 0; k < n; ++k) {
            Vec c_core[2], c_edge[2];
            const int m = geometry::segment_contacts(p0, u, w.vertices[k], Vec(w.vertices[(k + 1) % n] - w.vertices[k]),
                                                     c_core, c_edge);
            for (int j = 0; j < m; ++j) {
                const double d2 = (c_core[j] - closest_point(w, c_core[j])).squaredNorm();
                if (d2 < best_d2) best_d2 = d2, best = c_core[j];
            }
        }
        c[0] = best;
        return 1;
    }
    /// Whether x is left to the tile across seam sm: x lies beyond its edge (past(beyond)) and
    /// the polygon's closest point is on the shared stretch of that edge.
    template <class W, class Seam, class Past>
    static bool beyond_seam(const W& w, const Seam& sm, const Vec& x, Past past) {
        const Vec& a = w.vertices[sm.edge];
        const Vec ab = w.vertices[(sm.edge + 1) % w.vertices.size()] - a;
        if (!past(-ab.cross(x - a).dot(w.normal))) return false;
        const Vec q = closest_point(w, x);
        const double l2 = ab.squaredNorm();
        const double u = (q - a).dot(ab) / l2;
        const double tol = 1e-9;
        return (a + u * ab - q).squaredNorm() <= tol * tol * l2 && u >= sm.u0 - tol && u <= sm.u1 + tol;
    }
    /// The seams of w with the coplanar tile o: stretches of collinear, overlapping edges with o
    /// across them.
    template <class W>
    static void add_seams(W& w, const W& o, double tol) {
        const std::size_t n = w.vertices.size(), m = o.vertices.size();
        if (std::abs((o.point - w.point).dot(w.normal)) > tol * (w.vertices[1] - w.vertices[0]).norm()) return;
        Vec centroid = Vec::Zero();
        for (const auto& v : o.vertices) centroid += v;
        centroid /= static_cast<double>(m);
        for (std::size_t k = 0; k < n; ++k) {
            const Vec& a = w.vertices[k];
            const Vec ab = w.vertices[(k + 1) % n] - a;
            const double l2 = ab.squaredNorm(), len = std::sqrt(l2);
            if (ab.cross(centroid - a).dot(w.normal) >= 0.0) continue;  // o not across this edge
            for (std::size_t e = 0; e < m; ++e) {
                const Vec& c = o.vertices[e];
                const Vec& d = o.vertices[(e + 1) % m];
                auto off_line = [&](const Vec& p) { return ab.cross(p - a).norm() / len > tol * len; };
                if (off_line(c) || off_line(d)) continue;
                const double uc = (c - a).dot(ab) / l2, ud = (d - a).dot(ab) / l2;
                const double u0 = std::max(0.0, std::min(uc, ud)), u1 = std::min(1.0, std::max(uc, ud));
                if (u1 - u0 > tol) w.seams.push_back({static_cast<int>(k), o.id, u0, u1});
            }
        }
    }
};

}  // namespace rodem
