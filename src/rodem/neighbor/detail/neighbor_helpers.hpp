// SPDX-License-Identifier: MIT
// NeighborList<Dim>'s small members that only the builds, the insertion test and the box
// updates call: the build's sequence, the image shifts and codes, the cells of a point, the
// threads of a build. Included by neighbor_list.cpp only.
#pragma once
#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "rodem/geometry/segment.hpp"
#include "rodem/neighbor/neighbor_list.hpp"

namespace rodem {

template <int Dim>
bool NeighborList<Dim>::any_within(const Bodies<Dim>& b, const Vec& x, const Vec& a, double h, double reach) {
    auto hit = [&](int k) {
        // (A distributed run's mobile ghost is tested by its owner, where it is current.)
        if (b.fixed[b.sphere_body[k]] == 2) return false;
        const double d = reach + b.sphere_r[k];
        const double hk = b.sphere_half_length[k];
        // In a periodic box the nearest image of the sphere (a rod poured at a face meets those
        // across it).
        const Vec xk = periodic_.any ? Vec(x + periodic_.min_image_of(Vec(b.sphere_x[k] - x))) : b.sphere_x[k];
        if (h == 0.0 && hk == 0.0) return (xk - x).squaredNorm() < d * d;
        const Vec ak = b.a[b.sphere_body[k]];
        const Vec p0 = x - h * a, u = 2.0 * h * a, q0 = xk - hk * ak, v = 2.0 * hk * ak;
        return geometry::segment_distance2(p0, u, q0, v) < d * d;
    };
    int k0 = 0;
    // (The grid does not wrap: a periodic box tests every sphere; its lists are stale after the
    // first body poured anyway, add_body.)
    if (!periodic_.any && grid_valid_ && !stale_ && n_built_spheres_ >= 0 &&
        static_cast<int>(built_x_.size()) == b.n_bodies()) {
        gather_near(x, reach + h);
        for (int k : found_)
            if (hit(k)) return true;
        k0 = n_built_spheres_;  // and the spheres added since, one by one
    }
    for (int k = k0; k < b.n_spheres(); ++k)
        if (hit(k)) return true;
    return false;
}

template <int Dim>
void NeighborList<Dim>::build(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
    fold_extras();
    ++n_builds;
    stale_ = 0;
    set_shifts();
    built_offset = periodic_.offset, built_height = periodic_.length(Periodic<Dim>::gradient);
    built_hi = periodic_.hi, built_t = t, springs_only = 0;
    built_x_ = b.x;
    built_a_ = b.a;
    set_reaches(b);
    set_half_skins(b);
    springs_alone_ = false;
    build_pairs(b);
    build_walls(b, walls, t);
    build_blocks(b, walls);
    n_built_spheres_ = b.n_spheres();
}

template <int Dim>
void NeighborList<Dim>::set_reaches(const Bodies<Dim>& b) {
    reach_.assign(b.n_bodies(), 0.0);
    for (int k = 0; k < b.n_bodies(); ++k)
        for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s)
            reach_[k] = std::max(reach_[k], std::abs(b.sphere_offset[s]) + b.sphere_half_length[s]);
}

template <int Dim>
template <class Less>
void NeighborList<Dim>::sort_with_xi2(Less less) {
    with_xi2_.resize(pairs.size());
    for (std::size_t m = 0; m < pairs.size(); ++m) with_xi2_[m] = {pairs[m], pair_xi2[m]};
    std::sort(with_xi2_.begin(), with_xi2_.end(), [&](const WithXi2& a, const WithXi2& b) { return less(a.p, b.p); });
    for (std::size_t m = 0; m < pairs.size(); ++m) pairs[m] = with_xi2_[m].p, pair_xi2[m] = with_xi2_[m].xi2;
}

template <int Dim>
bool NeighborList<Dim>::wall_listed(const Bodies<Dim>& b, int k, const Wall<Dim>& w, double t) const {
    if (!w.active(t)) return false;
    if (w.unbounded()) return true;
    Vec nrm;
    const double gap = 2.0 * half_skin_[b.sphere_body[k]];  // (the sphere and the wall may close it till the next build)
    if (!(w.overlap(b.sphere_x[k], b.sphere_r[k] + b.sphere_half_length[k], nrm) > -gap)) return false;
    if (w.mesh && w.mesh->flat_inside[w.tri] && b.sphere_half_length[k] == 0.0) {
        // Inside a flat patch a triangle takes a sphere's contact only while the sphere's
        // projection onto the plane lies in it (MeshTopology::flat_inside): listed only where the
        // projection can reach it before the next build, a half skin away (the sphere's motion),
        // or the whole gap if the mesh moves too (at most 0.4 skin: Solver::walls_due). (A floor
        // of triangles smaller than the spheres lists a few of them, not every one within reach.)
        const Vec& x = b.sphere_x[k];
        const Vec p = x - (x - w.vertices[0]).dot(w.normal) * w.normal;
        const double reach = (w.moving ? gap : 0.5 * gap) * (1.0 + 1e-9) + w.mesh->tol;
        return (w.closest_point(p) - p).squaredNorm() <= reach * reach;
    }
    return true;
}

template <int Dim>
void NeighborList<Dim>::set_shifts() {
    for (int c = 0; c < n_images; ++c) {
        int code = c;
        Vec s = Vec::Zero(), u = Vec::Zero();
        for (int a = 0; a < Dim; ++a, code /= 3) {
            const int o = code % 3;  // 0: none, 1: +L, 2: -L
            if (o && periodic_.axis[a]) s[a] = o == 1 ? periodic_.length(a) : -periodic_.length(a);
            if (o && periodic_.shear && a == Periodic<Dim>::gradient) {
                // The image one box up is displaced by the offset and moves with the shear.
                const double up = o == 1 ? 1.0 : -1.0;
                s[Periodic<Dim>::flow] += up * periodic_.offset;
                u[Periodic<Dim>::flow] = up * periodic_.image_speed();
            }
        }
        shift[c] = s;
        vshift[c] = u;
        vshift_norm[c] = u.norm();
    }
}

template <int Dim>
int NeighborList<Dim>::image_of(const Vec& xi, const Vec& xj) const {
    if (!periodic_.any) return 0;
    if (periodic_.shear) return sheared_image_of(xi, xj);
    int code = 0, place = 1;
    for (int a = 0; a < Dim; ++a, place *= 3) {
        if (!periodic_.axis[a]) continue;
        const double d = xj[a] - xi[a], l = periodic_.length(a);
        if (d > 0.5 * l) code += 2 * place;        // j is one box up: shift it down
        else if (d < -0.5 * l) code += 1 * place;  // one box down: shift it up
    }
    return code;
}

template <int Dim>
int NeighborList<Dim>::sheared_image_of(const Vec& xi, const Vec& xj) const {
    constexpr int g = Periodic<Dim>::gradient, f = Periodic<Dim>::flow;
    int code = 0, place = 1;
    double dx = 0.0;
    for (int a = 0; a < g; ++a) place *= 3;
    const double dg = xj[g] - xi[g], lg = periodic_.length(g);
    if (dg > 0.5 * lg) code += 2 * place, dx = -periodic_.offset;
    else if (dg < -0.5 * lg) code += place, dx = periodic_.offset;
    place = 1;
    for (int a = 0; a < g; ++a, place *= 3) {
        if (!periodic_.axis[a]) continue;
        const double d = xj[a] - xi[a] + (a == f ? dx : 0.0), l = periodic_.length(a);
        if (d > 0.5 * l) code += 2 * place;
        else if (d < -0.5 * l) code += 1 * place;
    }
    return code;
}

template <int Dim>
long NeighborList<Dim>::grid_cell(const Vec& x, std::array<long, Dim>& c) const {
    long idx = 0;
    for (int a = Dim - 1; a >= 0; --a) {
        c[a] = std::clamp(static_cast<long>((x[a] - grid_lo_[a]) / grid_size_[a]), 0L, grid_dims_[a] - 1);
        idx = idx * grid_dims_[a] + c[a];
    }
    return idx;
}

template <int Dim>
long NeighborList<Dim>::rod_cell_of(const Vec& x, std::array<long, Dim>& c) const {
    long idx = 0;
    for (int a = Dim - 1; a >= 0; --a) {
        c[a] = std::clamp(static_cast<long>((x[a] - rod_lo_[a]) / rod_h_), 0L, rod_dims_[a] - 1);
        idx = idx * rod_dims_[a] + c[a];
    }
    return idx;
}

template <int Dim>
int NeighborList<Dim>::team_size(int n) const {
#ifdef _OPENMP
    if (n >= parallel_spheres) return omp_get_max_threads();
#endif
    return 1;
}

template <int Dim>
template <class T>
long NeighborList<Dim>::join_offsets(const std::vector<std::vector<T>>& runs, std::vector<long>& offset) {
    for (std::size_t u = 0; u < runs.size(); ++u) offset[u + 1] = offset[u] + static_cast<long>(runs[u].size());
    return offset[runs.size()];
}
}  // namespace rodem
