// SPDX-License-Identifier: MIT
// NeighborList<Dim>'s pair search (neighbor_list.hpp): the sphere grid, or whole rods binned in a
// grid of rod cells, both listing the same pairs in the same order (i, then j), with the springs
// of the last build carried over. Included by neighbor_list.cpp only.
#pragma once
#include "rodem/neighbor/neighbor_list.hpp"

namespace rodem {

template <int Dim>
void NeighborList<Dim>::build_pairs(const Bodies<Dim>& b) {
    const int n = b.n_spheres();
    const int n_threads = team_size(n);
    keep_old_pairs(n);
    if (b.n_bodies() < 2 || b.mobile.empty()) {  // nothing can pair: no grid at all
        pairs.clear();
        return;
    }
    Vec lo, hi;
    double r_max = 0.0;
    sphere_extent(b, n_threads, lo, hi, r_max);
    choose_cells(lo, hi, r_max, n);
    fill_cells(b, n_threads);
    // Each thread lists the pairs of a contiguous range of first spheres; the ranges are
    // joined in order, so the list does not depend on the number of threads.
    pair_first_.resize(n + 1);
    any_capsule_ = std::any_of(b.sphere_half_length.begin(), b.sphere_half_length.end(),
                               [](double half) { return half > 0.0; });
    by_rods_ = !periodic_.any && (rod_search == 1 || (rod_search < 0 && n >= 2 * b.n_bodies()));
    if (by_rods_) bin_rods(b);
    rod_near_.resize(n_threads);
    thread_found_.resize(n_threads);
    thread_offset_.assign(n_threads + 1, 0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
    {
        const int t = thread_id();
        auto& out = thread_found_[t];
        std::size_t n_out = 0;  // out[0, n_out) holds the pairs; out is only grown
        int i_begin = static_cast<int>(static_cast<long>(n) * t / n_threads);
        int i_end = static_cast<int>(static_cast<long>(n) * (t + 1) / n_threads);
        if (by_rods_) {
            const int nb = b.n_bodies();
            const int a0 = static_cast<int>(static_cast<long>(nb) * t / n_threads);
            const int a1 = static_cast<int>(static_cast<long>(nb) * (t + 1) / n_threads);
            i_begin = b.first_sphere[a0], i_end = b.first_sphere[a1];
            search_rods(b, a0, a1, out, n_out, rod_near_[t]);
        } else {
            for (int i = i_begin; i < i_end; ++i) search_sphere(b, i, out, n_out);
        }
        out.resize(n_out);
#pragma omp barrier
#pragma omp single
        {
            pairs.resize(join_offsets(thread_found_, thread_offset_));
            pair_xi2.resize(any_capsule_ ? pairs.size() : 0);
        }
        write_pairs(b, out, thread_offset_[t], i_begin, i_end, t == n_threads - 1);
    }
    pair_first_valid_ = true;
}

template <int Dim>
void NeighborList<Dim>::keep_old_pairs(int n) {
    // pairs keeps the size of the list before last: the join resizes it, and only the
    // elements beyond that are constructed (each element is then written whole).
    old_pairs_.swap(pairs);
    old_xi2_.swap(pair_xi2);
    pair_xi2.clear();
    // Where each first sphere's pairs begin in the old list: kept from the build that wrote
    // it, else counted (a pass over the whole old list).
    if (pair_first_valid_ && static_cast<int>(pair_first_.size()) == n + 1 &&
        pair_first_[n] == static_cast<long>(old_pairs_.size())) {
        old_first_.swap(pair_first_);
    } else {
        old_first_.assign(n + 1, 0);
        for (const auto& p : old_pairs_)
            if (p.i < n) ++old_first_[p.i + 1];
        for (int k = 0; k < n; ++k) old_first_[k + 1] += old_first_[k];
    }
    pair_first_valid_ = false;
}

template <int Dim>
void NeighborList<Dim>::sphere_extent(const Bodies<Dim>& b, int n_threads, Vec& lo, Vec& hi, double& r_max) {
    // Positions binned: wrapped into the box along periodic axes (a rod's spheres may stick
    // out of it). Per-thread bounds, joined in thread order (min/max: exact in any order).
    const int n = b.n_spheres();
    wrapped_.resize(n);
    thread_lo_.assign(n_threads, Vec::Constant(std::numeric_limits<double>::infinity()));
    thread_hi_.assign(n_threads, Vec::Constant(-std::numeric_limits<double>::infinity()));
    thread_r_.assign(n_threads, 0.0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
    {
        const int t = thread_id();
        Vec lo_t = thread_lo_[t], hi_t = thread_hi_[t];
        double r_t = 0.0;
        const int k0 = static_cast<int>(static_cast<long>(n) * t / n_threads);
        const int k1 = static_cast<int>(static_cast<long>(n) * (t + 1) / n_threads);
        for (int k = k0; k < k1; ++k) {
            wrapped_[k] = b.sphere_x[k];
            periodic_.wrap(wrapped_[k]);
            lo_t = lo_t.cwiseMin(wrapped_[k]);
            hi_t = hi_t.cwiseMax(wrapped_[k]);
            r_t = std::max(r_t, b.sphere_r[k] + b.sphere_half_length[k]);
        }
        thread_lo_[t] = lo_t, thread_hi_[t] = hi_t, thread_r_[t] = r_t;
    }
    lo = thread_lo_[0], hi = thread_hi_[0];
    r_max = 0.0;
    for (int t = 0; t < n_threads; ++t) {
        lo = lo.cwiseMin(thread_lo_[t]);
        hi = hi.cwiseMax(thread_hi_[t]);
        r_max = std::max(r_max, thread_r_[t]);
    }
    for (int a = 0; a < Dim; ++a)
        if (periodic_.axis[a]) lo[a] = periodic_.lo[a], hi[a] = periodic_.hi[a];
}

template <int Dim>
void NeighborList<Dim>::choose_cells(const Vec& lo, const Vec& hi, double r_max, int n) {
    double h = 2.0 * r_max + 2.0 * half_skin_max_;
    std::array<long, Dim> dims{};
    std::array<double, Dim> size{};  // cell size per axis (periodic axes: the box divided evenly)
    for (;;) {
        double total = 1.0;  // (a product of longs could wrap for a spread-out scene)
        for (int a = 0; a < Dim; ++a) {
            if (periodic_.axis[a]) {
                dims[a] = static_cast<long>(periodic_.length(a) / h);
                if (dims[a] < 3) {
                    pairs.clear();
                    throw std::runtime_error("periodic box shorter than 3 neighbour cells along an axis");
                }
                size[a] = periodic_.length(a) / dims[a];
            } else {
                dims[a] = detail::cells_along(hi[a] - lo[a], h);
                size[a] = h;
            }
            total *= static_cast<double>(dims[a]);
        }
        if (total <= 4.0 * n + 64) break;
        h *= 1.5;  // sparse scene: coarser cells keep the grid's memory linear in n
    }
    grid_lo_ = lo, grid_size_ = size, grid_dims_ = dims, bound_max_ = r_max;
    grid_valid_ = !periodic_.any;
}

template <int Dim>
void NeighborList<Dim>::fill_cells(const Bodies<Dim>& b, int n_threads) {
    const int n = b.n_spheres();
    long n_cells = 1;
    for (int a = 0; a < Dim; ++a) n_cells *= grid_dims_[a];
    cell_start_.assign(n_cells + 1, 0);
    sphere_cell_.resize(n);
#pragma omp parallel for num_threads(n_threads) schedule(static) if (n_threads > 1)
    for (int k = 0; k < n; ++k) {
        std::array<long, Dim> c{};
        sphere_cell_[k] = static_cast<int>(grid_cell(wrapped_[k], c));
    }
    for (int k = 0; k < n; ++k) {
        ++cell_start_[sphere_cell_[k] + 1];
    }
    for (long k = 0; k < n_cells; ++k) cell_start_[k + 1] += cell_start_[k];
    cell_items_.resize(n);
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (int k = 0; k < n; ++k) cell_items_[fill_[sphere_cell_[k]]++] = k;
    // What the search reads of a candidate, in cell order: one contiguous run per cell.
    cells_.resize(n);
#pragma omp parallel for num_threads(n_threads) schedule(static) if (n_threads > 1)
    for (int m = 0; m < n; ++m) {
        const int k = cell_items_[m];
        cells_[m] = {b.sphere_x[k], b.sphere_r[k] + b.sphere_half_length[k], half_skin_[b.sphere_body[k]], k,
                     b.id[b.sphere_body[k]]};
    }
}

template <int Dim>
typename NeighborList<Dim>::Around NeighborList<Dim>::cells_around(const std::array<long, Dim>& c) const {
    // The neighbouring cells are visited as runs along x (cells x-1, x, x+1 are consecutive in
    // the grid: one run, or two where a periodic x wraps) for each of the 3^(Dim-1) rows
    // around; the other axes' row coordinates are found once per sphere (wrapped, or -1 off
    // the grid). Cells hold one or two spheres: a loop per cell ended in a mispredicted branch
    // per cell, which cost more than the tests.
    const auto& dims = grid_dims_;
    Around r{};
    for (int a = 1; a < Dim; ++a)
        for (int e = 0; e < 3; ++e) {
            long ca = c[a] + e - 1;
            const bool out_of_box = ca < 0 || ca >= dims[a];
            if (ca < 0) ca = periodic_.axis[a] ? ca + dims[a] : -1;
            else if (ca >= dims[a]) ca = periodic_.axis[a] ? ca - dims[a] : -1;
            r.nb[a][e] = ca;
            if (a == Periodic<Dim>::gradient) r.across[e] = periodic_.shear && out_of_box;
        }
    r.n_runs = 1;
    if (!periodic_.axis[0]) {
        r.x_from[0] = std::max(c[0] - 1, 0L), r.x_to[0] = std::min(c[0] + 1, dims[0] - 1);
    } else if (c[0] == 0) {
        r.x_from[0] = 0, r.x_to[0] = 1, r.x_from[1] = r.x_to[1] = dims[0] - 1, r.n_runs = 2;
    } else if (c[0] == dims[0] - 1) {
        r.x_from[0] = r.x_to[0] = 0, r.x_from[1] = dims[0] - 2, r.x_to[1] = dims[0] - 1, r.n_runs = 2;
    } else {
        r.x_from[0] = c[0] - 1, r.x_to[0] = c[0] + 1;
    }
    return r;
}

template <int Dim>
void NeighborList<Dim>::search_sphere(const Bodies<Dim>& b, int i, std::vector<Found>& out, std::size_t& n_out) const {
    const auto& dims = grid_dims_;
    const int bi = b.sphere_body[i];
    // A pair whose first body is a mobile ghost (Bodies::fixed = 2, a process's copy of a body
    // another owns) is computed where that body is owned, and listed there only.
    if (b.fixed[bi] == 2) return;
    const int id_i = b.id[bi];
    const bool fixed_i = b.fixed[bi];
    const double sigma_i = half_skin_[bi];
    const Vec x_i = b.sphere_x[i];
    const double bound_i = b.sphere_r[i] + b.sphere_half_length[i];
    const bool capsule_i = b.sphere_half_length[i] > 0.0;
    std::array<long, Dim> c{};
    grid_cell(wrapped_[i], c);
    const Around around = cells_around(c);
    const std::size_t first = n_out;
    std::array<int, Dim> o{};  // row offsets (axes 1..Dim-1), 0..2
    for (;;) {
        long row = 0;
        bool ok = true;
        for (int a = Dim - 1; a >= 1; --a) {
            const long ca = around.nb[a][o[a]];
            ok = ok && ca >= 0;
            row = (row + ca) * dims[a - 1];
        }
        // Across the sheared faces the image row is displaced by the offset: its whole length
        // is searched. A pair whose image lies across those faces (found in such a row, or in
        // a near row when a sphere sticks out of the box) is listed with the margin the offset
        // may move before a rebuild.
        const bool row_across = around.across[o[Periodic<Dim>::gradient]];
        const long whole_from[1] = {0}, whole_to[1] = {dims[0] - 1};
        const long* from = row_across ? whole_from : around.x_from;
        const long* to = row_across ? whole_to : around.x_to;
        if (ok)
            for (int r = 0; r < (row_across ? 1 : around.n_runs); ++r) {
                const int m0 = cell_start_[row + from[r]], m1 = cell_start_[row + to[r] + 1];
                if (out.size() < n_out + (m1 - m0)) out.resize(2 * (n_out + (m1 - m0)) + 64);
                Found* dst = out.data();
                // Branch-free: every candidate is tested and written, and kept (the count
                // advanced) when it is near, of a body of a higher id, and not fixed with i
                // fixed. (Ordered by id, not by index, a pair has the same first body however
                // the bodies are laid out: renumbered in cell order, or a process's share.)
                for (int m = m0; m < m1; ++m) {
                    const Cell& cj = cells_[m];
                    const int j = cj.sphere;
                    const int image = image_of(x_i, cj.x);
                    const double cut = bound_i + cj.bound + (sigma_i + cj.sigma) + (crosses(image) ? shear_margin : 0.0);
                    const Vec xj = cj.x + shift[image];
                    bool near = (xj - x_i).squaredNorm() < cut * cut;
                    near = near && cj.id > id_i && !(fixed_i && b.fixed[b.sphere_body[j]]);
                    dst[n_out] = {i, j, image};
                    n_out += near;
                }
            }
        int a = 1;
        while (a < Dim && o[a] == 2) o[a++] = 0;
        if (a == Dim) break;
        ++o[a];
    }
    if (any_capsule_) capsule_filter(b, i, capsule_i, out, first, n_out);
    // Increasing j within i: memory order of the second spheres, and an order that does not
    // depend on how the cells happened to be visited (a handful per sphere: an insertion sort).
    for (std::size_t e = first + 1; e < n_out; ++e) {
        const Found f = out[e];
        std::size_t k = e;
        for (; k > first && out[k - 1].j > f.j; --k) out[k] = out[k - 1];
        out[k] = f;
    }
}

template <int Dim>
void NeighborList<Dim>::write_pairs(const Bodies<Dim>& b, const std::vector<Found>& out, long o, int i_begin,
                                    int i_end, bool last) {
    // Each thread writes its part of the list in place. Springs are carried from the old
    // list, whose pairs of each i are in increasing j too: a merge. And where each first
    // sphere's pairs begin, for the next build's merge.
    int m = 0, m_end = 0, last_i = -1, next_first = i_begin;
    for (const Found& f : out) {
        if (f.i != last_i) {
            last_i = f.i, m = old_first_[f.i], m_end = old_first_[f.i + 1];
            while (next_first <= f.i) pair_first_[next_first++] = static_cast<int>(o);
        }
        while (m < m_end && old_pairs_[m].j < f.j) ++m;
        const bool kept = m < m_end && old_pairs_[m].j == f.j;
        pairs[o] = {f.i, f.j, kept ? old_pairs_[m].xi : Vec::Zero(), b.sphere_body[f.i], b.sphere_body[f.j], f.image, -1};
        if (any_capsule_) pair_xi2[o] = kept && !old_xi2_.empty() ? old_xi2_[m] : Vec(Vec::Zero());
        ++o;
    }
    while (next_first < i_end) pair_first_[next_first++] = static_cast<int>(o);
    if (last) pair_first_[b.n_spheres()] = static_cast<int>(o);
}

template <int Dim>
void NeighborList<Dim>::capsule_filter(const Bodies<Dim>& b, int i, bool capsule_i, std::vector<Found>& out,
                                       std::size_t first, std::size_t& n_out) const {
    const int bi = b.sphere_body[i];
    bool dropped = false;
    for (std::size_t e = first; e < n_out; ++e) {
        const Found f = out[e];
        const double hj = b.sphere_half_length[f.j];
        if (!capsule_i && hj == 0.0) continue;
        const double hi_ = b.sphere_half_length[i];
        const int bj = b.sphere_body[f.j];
        const Vec xj = b.sphere_x[f.j] + shift[f.image];
        const Vec u = (2.0 * hi_) * b.a[bi], v = (2.0 * hj) * b.a[bj];
        const Vec p0 = b.sphere_x[i] - 0.5 * u, q0 = xj - 0.5 * v;
        double sa = 0.0, tb = 0.0;
        geometry::closest_parameters(p0, u, q0, v, sa, tb);
        const double reach = b.sphere_r[i] + b.sphere_r[f.j] + (half_skin_[bi] + half_skin_[bj]) +
                             (crosses(f.image) ? shear_margin : 0.0);
        if (!((q0 + tb * v - p0 - sa * u).squaredNorm() < reach * reach)) out[e].j = -1, dropped = true;
    }
    if (dropped) {
        std::size_t kept = first;
        for (std::size_t e = first; e < n_out; ++e)
            if (out[e].j >= 0) out[kept++] = out[e];
        n_out = kept;
    }
}

template <int Dim>
void NeighborList<Dim>::bin_rods(const Bodies<Dim>& b) {
    const int nb = b.n_bodies();
    rods_.resize(nb);
    double R_max = 0.0;
    Vec lo = Vec::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int k = 0; k < nb; ++k) {
        Rod& r = rods_[k];
        r.x = b.x[k], r.a = b.a[k];
        r.E = 0.0, r.bound = 0.0;
        for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s) {
            r.E = std::max(r.E, std::abs(b.sphere_offset[s]));
            r.bound = std::max(r.bound, b.sphere_r[s] + b.sphere_half_length[s]);
        }
        r.first = b.first_sphere[k], r.N = b.first_sphere[k + 1] - r.first;
        r.inv_s = r.N > 1 ? 1.0 / b.shape[k].s : 0.0;  // (the scene checks s > 0)
        r.fixed = b.fixed[k];
        r.id = b.id[k];
        r.sigma = half_skin_[k];
        r.scale = r.x.cwiseAbs().maxCoeff() + r.E;
        R_max = std::max(R_max, r.E + r.bound);
        lo = lo.cwiseMin(r.x), hi = hi.cwiseMax(r.x);
    }
    // Cells of a half of that, searched two deep: the 5^Dim cells around hold fewer
    // bodies than 3^Dim cells of the full size.
    double h = (2.0 * R_max + 2.0 * half_skin_max_) * (1.0 + 1e-6) / rod_cell_depth;
    for (;;) {
        double total = 1.0;
        for (int a = 0; a < Dim; ++a) {
            rod_dims_[a] = detail::cells_along(hi[a] - lo[a], h);
            total *= static_cast<double>(rod_dims_[a]);
        }
        if (total <= 4.0 * nb + 64) break;
        h *= 1.5;
    }
    rod_lo_ = lo, rod_h_ = h;
    long n_cells = 1;
    for (int a = 0; a < Dim; ++a) n_cells *= rod_dims_[a];
    rod_cell_start_.assign(n_cells + 1, 0);
    rod_cell_.resize(nb);
    for (int k = 0; k < nb; ++k) {
        std::array<long, Dim> c{};
        rod_cell_[k] = static_cast<int>(rod_cell_of(rods_[k].x, c));
        ++rod_cell_start_[rod_cell_[k] + 1];
    }
    for (long k = 0; k < n_cells; ++k) rod_cell_start_[k + 1] += rod_cell_start_[k];
    rod_keys_.resize(nb);
    fill_.assign(rod_cell_start_.begin(), rod_cell_start_.end() - 1);
    for (int k = 0; k < nb; ++k)
        rod_keys_[fill_[rod_cell_[k]]++] = {rods_[k].x, rods_[k].E + rods_[k].bound, rods_[k].sigma, k, rods_[k].id,
                                             rods_[k].fixed};
}

template <int Dim>
void NeighborList<Dim>::search_rods(const Bodies<Dim>& b, int a0, int a1, std::vector<Found>& out,
                                    std::size_t& n_out, std::vector<Near>& near) const {
    for (int ka = a0; ka < a1; ++ka) {
        if (rods_[ka].fixed == 2) continue;  // (a mobile ghost's pairs: where it is owned, see search_sphere)
        const std::size_t kept = rod_windows(ka, near, rods_near(ka, near));
        rod_pairs(b, rods_[ka], near, kept, out, n_out);
    }
}

template <int Dim>
std::size_t NeighborList<Dim>::rods_near(int ka, std::vector<Near>& near) const {
    const Rod& A = rods_[ka];
    const int id_a = A.id;
    const double R_A = A.E + A.bound;
    std::array<long, Dim> c{}, c0{}, c1{};
    rod_cell_of(A.x, c);
    for (int a = 0; a < Dim; ++a)
        c0[a] = std::max(c[a] - rod_cell_depth, 0L), c1[a] = std::min(c[a] + rod_cell_depth, rod_dims_[a] - 1);
    // Bodies of higher ids with centres within R_A + R_B + their half skins, the cells visited as runs
    // along x (consecutive in the grid).
    std::size_t n_near = 0;
    std::array<long, Dim> q = c0;
    for (;;) {
        long row = 0;
        for (int a = Dim - 1; a >= 1; --a) row = (row + q[a]) * rod_dims_[a - 1];
        const int m0 = rod_cell_start_[row + c0[0]], m1 = rod_cell_start_[row + c1[0] + 1];
        if (near.size() < n_near + (m1 - m0)) near.resize(2 * (n_near + (m1 - m0)) + 16);
        Near* dst = near.data();
        for (int m = m0; m < m1; ++m) {
            const RodKey& key = rod_keys_[m];
            const double reach = (R_A + key.R + (A.sigma + key.sigma)) * rod_slack;
            const bool pass = key.id > id_a && !(A.fixed && key.fixed) && (key.x - A.x).squaredNorm() < reach * reach;
            dst[n_near].body = key.body;
            n_near += pass;
        }
        int a = 1;
        while (a < Dim && q[a] == c1[a]) q[a] = c0[a], ++a;
        if (a == Dim) break;
        ++q[a];
    }
    return n_near;
}

template <int Dim>
std::size_t NeighborList<Dim>::rod_windows(int ka, std::vector<Near>& near, std::size_t n_near) const {
    const Rod& A = rods_[ka];
    auto seg_dist2 = [](const Vec& p, const Rod& r) {
        const Vec d = p - r.x;
        const double t = std::clamp(d.dot(r.a), -r.E, r.E);
        return (d - t * r.a).squaredNorm();
    };
    // The range of A's spheres near each one's axis line (a point for a single sphere or
    // capsule: its centre), in increasing body.
    std::size_t kept = 0;
    for (std::size_t e = 0; e < n_near; ++e) {
        const Rod& B = rods_[near[e].body];
        const double cut = (A.bound + B.bound + (A.sigma + B.sigma)) * rod_slack;
        // Each centre against the other's segment of sphere centres first (cheap, and
        // robust: point-segment distances do not cancel).
        const double ra = B.E + cut, rb = A.E + cut;
        if (seg_dist2(B.x, A) >= ra * ra || seg_dist2(A.x, B) >= rb * rb) continue;
        int k0 = 0, k1 = A.N - 1;
        if (A.N > 1) {
            const Vec d0 = A.x - B.x;
            Vec p = d0, u = A.a;
            if (B.N > 1) p -= d0.dot(B.a) * B.a, u -= A.a.dot(B.a) * B.a;
            const double u2 = u.squaredNorm();
            if (u2 > 1e-6) {  // (else nearly parallel: every sphere of A is in range)
                const double o = -p.dot(u) / u2;
                const double f_min = (p + o * u).squaredNorm();
                if (f_min >= cut * cut) continue;
                const double hw = std::sqrt((cut * cut - f_min) / u2) + 1e-6 * (cut + A.E + std::abs(o));
                const double lo = (o - hw + A.E) * A.inv_s, hi = (o + hw + A.E) * A.inv_s;
                if (hi < -1e-6 || lo > A.N - 1 + 1e-6) continue;
                k0 = static_cast<int>(std::ceil(std::max(lo - 1e-6, 0.0)));
                k1 = static_cast<int>(std::floor(std::min(hi + 1e-6, A.N - 1.0)));
                if (k0 > k1) continue;
            }
        }
        near[kept++] = {near[e].body, A.first + k0, A.first + k1};
    }
    for (std::size_t e = 1; e < kept; ++e) {  // by body: the partners come in increasing j
        const Near r = near[e];
        std::size_t k = e;
        for (; k > 0 && near[k - 1].body > r.body; --k) near[k] = near[k - 1];
        near[k] = r;
    }
    return kept;
}

template <int Dim>
void NeighborList<Dim>::rod_pairs(const Bodies<Dim>& b, const Rod& A, const std::vector<Near>& near,
                                  std::size_t kept, std::vector<Found>& out, std::size_t& n_out) const {
    // Per sphere of A, the window of each rod in range.
    for (int i = A.first; i < A.first + A.N; ++i) {
        const Vec x_i = b.sphere_x[i];
        const double bound_i = b.sphere_r[i] + b.sphere_half_length[i];
        const double scale_i = x_i.cwiseAbs().maxCoeff();
        const std::size_t first = n_out;
        for (std::size_t e = 0; e < kept; ++e) {
            if (i < near[e].i0 || i > near[e].i1) continue;
            const Rod& B = rods_[near[e].body];
            int k0 = 0, k1 = B.N - 1;
            if (B.N > 1) {
                const double cut =
                    (bound_i + B.bound + (A.sigma + B.sigma)) * rod_slack + 1e-14 * (scale_i + B.scale);
                const Vec d = x_i - B.x;
                const double t = d.dot(B.a);
                const double perp2 = (d - t * B.a).squaredNorm();
                if (perp2 >= cut * cut) continue;
                const double w = std::sqrt(cut * cut - perp2);
                const double u0 = (t - w + B.E) * B.inv_s, u1 = (t + w + B.E) * B.inv_s;
                if (u1 < -1e-6 || u0 > B.N - 1 + 1e-6) continue;
                k0 = static_cast<int>(std::ceil(std::max(u0 - 1e-6, 0.0)));
                k1 = static_cast<int>(std::floor(std::min(u1 + 1e-6, B.N - 1.0)));
            }
            if (out.size() < n_out + (k1 - k0 + 1)) out.resize(2 * (n_out + (k1 - k0 + 1)) + 64);
            Found* dst = out.data();
            for (int k = k0; k <= k1; ++k) {  // the sphere search's test, branch-free
                const int j = B.first + k;
                const double cut = bound_i + (b.sphere_r[j] + b.sphere_half_length[j]) + (A.sigma + B.sigma);
                const Vec xj = b.sphere_x[j] + shift[0];
                dst[n_out] = {i, j, 0};
                n_out += (xj - x_i).squaredNorm() < cut * cut;
            }
        }
        if (any_capsule_) capsule_filter(b, i, b.sphere_half_length[i] > 0.0, out, first, n_out);
    }
}

}  // namespace rodem
