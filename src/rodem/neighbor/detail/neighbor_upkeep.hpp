// SPDX-License-Identifier: MIT
// NeighborList<Dim>'s upkeep between and around builds (neighbor_list.hpp): renumbering, bodies
// added between builds (the extras) and their folding in, the per-body half skins, the wall
// contacts and the force pass's blocks. Included by neighbor_list.cpp only.
#pragma once
#include "rodem/neighbor/neighbor_list.hpp"

namespace rodem {

template <int Dim>
void NeighborList<Dim>::install_springs(std::vector<PairContact<Dim>> springs, std::vector<Vec> springs2,
                                        std::vector<WallContact<Dim>> walls) {
    pairs = std::move(springs);
    pair_xi2 = std::move(springs2);
    wall_contacts = std::move(walls);
    extra_pairs.clear(), extra_xi2.clear(), extra_walls.clear();
    block_body_first.clear(), block_pair_first.clear(), block_wall_first.clear(), block_slot_first.clear();
    slot_body.clear();
    pair_first_valid_ = false;
    grid_valid_ = false;
    n_built_spheres_ = -1;
    springs_alone_ = true;
    invalidate();
}

template <int Dim>
void NeighborList<Dim>::set_reference(const Bodies<Dim>& b, std::vector<Vec> x, std::vector<Vec> a,
                                      std::vector<double> h) {
    built_x_ = std::move(x), built_a_ = std::move(a), half_skin_ = std::move(h);
    set_reaches(b);
    derive_half_skins();
    springs_only = 1;
}

template <int Dim>
void NeighborList<Dim>::drop_reference(const Bodies<Dim>& b) {
    built_x_.clear(), built_a_.clear();
    set_reaches(b);
    half_skin_.assign(b.n_bodies(), 0.5 * skin);
    derive_half_skins();
    built_hi = Vec::Zero(), built_t = 0.0;  // (of no build)
    springs_only = 0;
    stale_ = 1;
}

template <int Dim>
void NeighborList<Dim>::remap(const std::vector<int>& new_index) {
    fold_extras();
    pair_first_valid_ = false;
    const bool two = !pair_xi2.empty();
    std::size_t o = 0;
    for (std::size_t m = 0; m < pairs.size(); ++m) {
        const auto p = pairs[m];
        const int i = new_index[p.i], j = new_index[p.j];
        if (i < 0 || j < 0) continue;
        pairs[o] = p;
        if (two) pair_xi2[o] = pair_xi2[m];
        pairs[o].i = i, pairs[o].j = j;  // (the first sphere's body keeps the lower id)
        ++o;
    }
    pairs.resize(o);
    auto less = [](const auto& p, const auto& q) { return p.i < q.i || (p.i == q.i && p.j < q.j); };
    if (two) {
        pair_xi2.resize(o);
        sort_with_xi2(less);
    } else {
        std::sort(pairs.begin(), pairs.end(), less);
    }
    o = 0;
    for (const auto& w : wall_contacts)
        if (new_index[w.sphere] >= 0) wall_contacts[o++] = {new_index[w.sphere], w.wall, w.xi, w.xi2};
    wall_contacts.resize(o);
    std::sort(wall_contacts.begin(), wall_contacts.end(), [](const auto& p, const auto& q) {
        return p.sphere < q.sphere || (p.sphere == q.sphere && p.wall < q.wall);
    });
    invalidate();
}

template <int Dim>
void NeighborList<Dim>::add_body(const Bodies<Dim>& b, int k, const std::vector<Wall<Dim>>& walls, double t) {
    if (periodic_.any || stale_ || n_built_spheres_ < 0 || static_cast<int>(built_x_.size()) != k ||
        k + 1 != b.n_bodies()) {
        invalidate();
        return;
    }
    built_x_.push_back(b.x[k]);
    built_a_.push_back(b.a[k]);
    double reach = 0.0;
    for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s)
        reach = std::max(reach, std::abs(b.sphere_offset[s]) + b.sphere_half_length[s]);
    reach_.push_back(reach);
    const double sigma_k = 0.5 * skin;  // (a new body's skin is the base one)
    half_skin_.push_back(sigma_k);
    half_skin2_.push_back(sigma_k * sigma_k);
    // A built body j may have moved its half skin sigma_j since and may move sigma_j back.
    const double margin = 2.0 * half_skin_max_ + sigma_k;
    for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s) {
        const Vec& x = b.sphere_x[s];
        const double bound_s = b.sphere_r[s] + b.sphere_half_length[s];
        auto consider = [&](int j) {
            const int bj = b.sphere_body[j];
            if (bj == k || (b.fixed[k] && b.fixed[bj])) return;
            const double cut = bound_s + b.sphere_r[j] + b.sphere_half_length[j] + (2.0 * half_skin_[bj] + sigma_k);
            if ((b.sphere_x[j] - x).squaredNorm() < cut * cut)
                extra_pairs.push_back({j, s, Vec::Zero(), bj, k, 0, -1}), extra_xi2.push_back(Vec::Zero());
        };
        if (grid_valid_) {
            // Spheres of the last build, from the cells around x, in increasing index like
            // the scan.
            gather_near(x, bound_s + margin);
            std::sort(found_.begin(), found_.end());
            for (int j : found_) consider(j);
        } else {
            for (int j = 0; j < n_built_spheres_; ++j) consider(j);
        }
        for (int j = n_built_spheres_; j < b.first_sphere[k]; ++j) consider(j);  // added since
        if (b.fixed[k]) continue;  // fixed bodies meet no wall (as in build_walls)
        if (wall_grid_.valid()) {
            // (A wall has moved less than 0.4 skin since the grid was built.)
            wall_grid_.gather(x, b.sphere_r[s] + b.sphere_half_length[s] + 2.0 * sigma_k + skin, grid_found_, grid_seen_);
            for (int q : grid_found_)
                if (wall_listed(b, s, walls[q], t)) extra_walls.push_back({s, q, Vec::Zero(), Vec::Zero()});
        } else {
            for (const auto& w : walls)
                if (wall_listed(b, s, w, t)) extra_walls.push_back({s, w.id, Vec::Zero(), Vec::Zero()});
        }
    }
}

template <int Dim>
void NeighborList<Dim>::set_half_skins(const Bodies<Dim>& b) {
    if (static_cast<int>(given_half_skins_.size()) == b.n_bodies())
        half_skin_ = std::move(given_half_skins_);
    else
        grow_half_skins(b);
    given_half_skins_.clear();
    derive_half_skins();
}

template <int Dim>
void NeighborList<Dim>::derive_half_skins() {
    half_skin2_.resize(half_skin_.size());
    half_skin_max_ = 0.5 * skin;
    for (std::size_t k = 0; k < half_skin_.size(); ++k)
        half_skin2_[k] = half_skin_[k] * half_skin_[k], half_skin_max_ = std::max(half_skin_max_, half_skin_[k]);
}

template <int Dim>
void NeighborList<Dim>::grow_half_skins(const Bodies<Dim>& b) {
    const int nb = b.n_bodies();
    const double base = 0.5 * skin;
    half_skin_.assign(nb, base);
    half_skin_max_ = base;
    double growth = skin_growth;
    if (growth > 1.0 && periodic_.any) {
        // The periodic grid needs 3 cells per axis of at least 2 r_max + 2 sigma_max.
        double r_max = 0.0, l_min = std::numeric_limits<double>::infinity();
        for (int k = 0; k < b.n_spheres(); ++k) r_max = std::max(r_max, b.sphere_r[k] + b.sphere_half_length[k]);
        if (census_) r_max = census_->max(r_max);
        for (int a = 0; a < Dim; ++a)
            if (periodic_.axis[a]) l_min = std::min(l_min, periodic_.length(a));
        growth = std::min(growth, (l_min / 3.0 * (1.0 - 1e-9) - 2.0 * r_max) / skin);
    }
    const auto n_here = static_cast<long>(b.mobile.size());
    const long n_mobile = census_ ? census_->sum(n_here) : n_here;
    // (After lists of springs alone, e.g. a restart, every body counts as crowded until a build.)
    if (growth > 1.0 && n_mobile > 0 && base > 0.0 && !springs_alone_) {
        // Crowded bodies keep skin/2: in a dense flow a grown skin would list many more
        // pairs (a shell of width 2 sigma holds ~(1 + 2 sigma/d)^3 times the neighbours),
        // while a body in free flight has few around it. Crowded: more than crowd_limit
        // partners per sphere within a skin now, counted in the lists of the last build
        // (which hold every such pair of a body that has not moved far since; with the
        // periodic images of that build, so a body wrapped since may be counted short: a
        // matter of cost only, like every choice of sigma).
        auto& n_close = n_close_;
        n_close.assign(nb, 0);
        // (By the spheres' bodies: a renumbering since the build, e.g. bodies removed, updates
        // a pair's spheres but not its bodies, which the build rewrites.)
        for (const auto& p : pairs)
            if (within(b, p, skin)) ++n_close[b.sphere_body[p.i]], ++n_close[b.sphere_body[p.j]];
        if (census_) census_->add_counts(n_close);  // (each pair is listed on one process)
        auto speed = [&](int k) { return b.v[k].norm() + std::sqrt(Space<Dim>::dot(b.w[k], b.w[k])) * reach_[k]; };
        auto& u = speed_scratch_;
        u.resize(b.mobile.size());
        for (std::size_t m = 0; m < b.mobile.size(); ++m) u[m] = speed(b.mobile[m]);
        const double u_ref = reference_speed(u, n_mobile, growth);
        if (u_ref > 0.0)
            for (int k : b.mobile) {
                if (n_close[k] > crowd_limit * b.n_spheres_of(k)) continue;
                const double sigma = base * std::clamp(speed(k) / u_ref, 1.0, growth);
                half_skin_[k] = sigma;
                half_skin_max_ = std::max(half_skin_max_, sigma);
            }
    }
}

template <int Dim>
double NeighborList<Dim>::reference_speed(std::vector<double>& u, long n_mobile, double growth) const {
    double u_sum = 0.0;  // (finite iff every speed is: the selection needs numbers)
    for (double v : u) u_sum += v;
    bool finite = std::isfinite(u_sum);
    if (census_) finite = census_->max(finite ? 0.0 : 1.0) == 0.0;  // (finite on every process)
    if (!finite) return 0.0;
    const auto q = static_cast<long>(skin_quantile * static_cast<double>(n_mobile - 1));
    double u_max = u.empty() ? 0.0 : *std::max_element(u.begin(), u.end());
    double u_q = 0.0;
    if (census_) {
        u_max = census_->max(u_max);
        u_q = census_->select(u, q);
    } else {
        std::nth_element(u.begin(), u.begin() + q, u.end());
        u_q = u[q];
    }
    return std::max(u_q, u_max / growth);
}

template <int Dim>
void NeighborList<Dim>::gather_near(const Vec& x, double reach) {
    found_.clear();
    const double R = reach + bound_max_ + half_skin_max_;
    std::array<long, Dim> c0{}, c1{};
    for (int a = 0; a < Dim; ++a) {
        c0[a] = std::clamp(static_cast<long>(std::floor((x[a] - R - grid_lo_[a]) / grid_size_[a])), 0L, grid_dims_[a] - 1);
        c1[a] = std::clamp(static_cast<long>(std::floor((x[a] + R - grid_lo_[a]) / grid_size_[a])), 0L, grid_dims_[a] - 1);
    }
    std::array<long, Dim> c = c0;
    for (;;) {
        long idx = 0;
        for (int a = Dim - 1; a >= 0; --a) idx = idx * grid_dims_[a] + c[a];
        for (int m = cell_start_[idx]; m < cell_start_[idx + 1]; ++m) found_.push_back(cells_[m].sphere);
        int a = 0;
        while (a < Dim && c[a] == c1[a]) c[a] = c0[a], ++a;
        if (a == Dim) break;
        ++c[a];
    }
}

template <int Dim>
void NeighborList<Dim>::fold_extras() {
    if (!extra_pairs.empty()) {
        auto less = [](const auto& p, const auto& q) { return p.i < q.i || (p.i == q.i && p.j < q.j); };
        const bool two = !pair_xi2.empty() || std::any_of(extra_xi2.begin(), extra_xi2.end(),
                                                          [](const Vec& x) { return x.squaredNorm() != 0.0; });
        if (two) {
            // (Rare: capsules poured in.) The second springs travel with their pairs; every
            // (i, j) is listed once (an extra pairs an added sphere), so one sort gives the
            // order of the merge below.
            pair_xi2.resize(pairs.size(), Vec::Zero());
            pairs.insert(pairs.end(), extra_pairs.begin(), extra_pairs.end());
            pair_xi2.insert(pair_xi2.end(), extra_xi2.begin(), extra_xi2.end());
            sort_with_xi2(less);
        } else {
            std::stable_sort(extra_pairs.begin(), extra_pairs.end(), less);
            merged_.resize(pairs.size() + extra_pairs.size());
            std::merge(pairs.begin(), pairs.end(), extra_pairs.begin(), extra_pairs.end(), merged_.begin(), less);
            pairs.swap(merged_);
        }
        extra_pairs.clear();
        extra_xi2.clear();
        pair_first_valid_ = false;
    }
    wall_contacts.insert(wall_contacts.end(), extra_walls.begin(), extra_walls.end());
    extra_walls.clear();
    grid_valid_ = false;
}

template <int Dim>
void NeighborList<Dim>::build_blocks(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls) {
    const int nb = b.n_bodies();
    // Work per body, then cut into blocks of about equal work, as many as there are runs of
    // block_contacts contacts (small scenes stay in one block and run without a thread team).
    // A listed pair costs its distance test every step; one that touches costs the whole
    // contact too, about ten times more (silo profile): weigh by what touches now, so the
    // dense bottom of a pile is not one thread's share; wall contacts likewise (weighing
    // them all as half touching gave the first thread, which holds the silo floor's rods,
    // 30 % vs 24 % of the pass's samples). Deterministic: positions only.
    auto& load = load_;  // members, so a rebuild allocates nothing once the sizes settle
    load.assign(nb + 1, 0);
    long total = 0;
    each_load(b, walls, [&](int k, long w) { load[k] += w, total += w; });
    const long count = static_cast<long>(pairs.size() + wall_contacts.size());
    // A multiple of 4 once there are several, so that a static share over 2 or 4 threads
    // (the slot loop; the contact loop beyond 2 threads) is even: 15 blocks on 2 threads
    // gave one of them 8/7 of the other's.
    long blocks = std::clamp(count / std::max(block_contacts, 1L), 1L, 64L);
    if (blocks > 1) blocks = (blocks + 3) / 4 * 4;
    const long target = (total + blocks - 1) / blocks;
    block_body_first.assign(1, 0);
    long acc = 0;
    for (int k = 0; k < nb; ++k) {
        acc += load[k];
        if (acc >= target && k + 1 < nb && static_cast<long>(block_body_first.size()) < blocks) {
            block_body_first.push_back(k + 1);
            acc = 0;
        }
    }
    block_body_first.push_back(nb);
    const int nbl = n_blocks();
    body_block_.resize(nb);
    for (int k = 0; k < nbl; ++k)
        for (int q = block_body_first[k]; q < block_body_first[k + 1]; ++q) body_block_[q] = k;
    block_pair_first.assign(nbl + 1, 0);
    block_wall_first.assign(nbl + 1, 0);
    block_slot_first.assign(nbl + 1, 0);
    for (const auto& p : pairs) {
        ++block_pair_first[body_block_[p.bi] + 1];
        if (body_block_[p.bj] != body_block_[p.bi]) ++block_slot_first[body_block_[p.bj] + 1];
    }
    for (const auto& w : wall_contacts) ++block_wall_first[body_block_[b.sphere_body[w.sphere]] + 1];
    for (int k = 0; k < nbl; ++k) {
        block_pair_first[k + 1] += block_pair_first[k];
        block_wall_first[k + 1] += block_wall_first[k];
        block_slot_first[k + 1] += block_slot_first[k];
    }
    slot_body.resize(block_slot_first[nbl]);
    auto& fill = fill_;
    fill.assign(block_slot_first.begin(), block_slot_first.end() - 1);
    for (std::size_t m = 0; m < pairs.size(); ++m) {
        auto& p = pairs[m];
        p.slot = -1;
        if (body_block_[p.bj] != body_block_[p.bi]) {
            p.slot = fill[body_block_[p.bj]]++;
            slot_body[p.slot] = p.bj;
        }
    }
    mark_sphere_blocks(b);
}

template <int Dim>
void NeighborList<Dim>::mark_sphere_blocks(const Bodies<Dim>& b) {
    const int nbl = n_blocks(), nb = b.n_bodies();
    const long np = static_cast<long>(pairs.size());
    block_spheres.assign(std::max(nbl, 0), 0);
    n_sphere_blocks_ = 0;
    if (static_cast<int>(block_pair_first.size()) != nbl + 1) return;  // (loaded lists not yet checked: none)
    auto sphere = [&](long q) { return q >= 0 && q < nb && b.shape[q].is_sphere(); };
    for (int k = 0; k < nbl; ++k) {
        bool all = true;
        for (long q = block_body_first[k]; all && q < block_body_first[k + 1]; ++q) all = sphere(q);
        for (long m = std::max(block_pair_first[k], 0); all && m < std::min<long>(block_pair_first[k + 1], np); ++m)
            all = sphere(pairs[m].bj);
        block_spheres[k] = all;
        n_sphere_blocks_ += all;
    }
}

template <int Dim>
void NeighborList<Dim>::build_walls(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
    old_walls_.swap(wall_contacts);
    wall_contacts.clear();
    const long nm = static_cast<long>(b.mobile.size());
    if (walls.empty() || nm == 0) return;
    const int n_threads = team_size(b.n_spheres());
    thread_walls_.resize(n_threads);
    thread_near_.resize(n_threads);
    // Many walls (a mesh): the candidates of a body from a grid of their boxes.
    double body_size = 0.0;
    for (long m = 0; m < nm; ++m) {
        const int k = b.mobile[m];
        body_size = std::max(body_size, reach_[k] + 2.0 * half_skin_[k]);
    }
    for (int k = 0; k < b.n_spheres(); ++k) body_size = std::max(body_size, reach_[b.sphere_body[k]] + b.sphere_r[k]);
    wall_grid_.build(walls, t, 2.0 * body_size);
    thread_seen_.resize(n_threads);
    thread_cand_.resize(n_threads);
    grid_seen_.assign(walls.size(), 0);
    thread_wall_offset_.assign(n_threads + 1, 0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
    {
    const int th = thread_id();
    // Each thread lists the spheres of a contiguous run of mobile bodies (increasing sphere
    // index), so joining the runs in order gives the list of one thread.
    auto& out = thread_walls_[th];
    out.clear();
    const long m0 = nm * th / n_threads, m1 = nm * (th + 1) / n_threads;
    auto& near = thread_near_[th];  // the walls a body's bounding sphere comes within its skin of
    auto& seen = thread_seen_[th];
    seen.assign(wall_grid_.valid() ? walls.size() : 0, 0);
    auto& grid_cand = thread_cand_[th];
    // Old entries are ordered by (sphere, wall): merge, from the run's first sphere.
    std::size_t o = 0;
    if (m0 < m1) {
        const int first = b.first_sphere[b.mobile[m0]];
        o = std::lower_bound(old_walls_.begin(), old_walls_.end(), first,
                             [](const auto& e, int k) { return e.sphere < k; }) - old_walls_.begin();
    }
    for (long m = m0; m < m1; ++m) {
        const int body = b.mobile[m];
        // Whole body first: the distance to a convex wall (or the side of a plane) changes
        // by at most |offset| from the body's centre to a sphere's, so a wall that the bound
        // R = max(|offset| + r + half length) keeps beyond its skin lists none of its spheres.
        // A hair of slack keeps the test from deciding on rounding.
        double R = 0.0;
        for (int k = b.first_sphere[body]; k < b.first_sphere[body + 1]; ++k)
            R = std::max(R, std::abs(b.sphere_offset[k]) + b.sphere_r[k] + b.sphere_half_length[k]);
        near.clear();
        auto consider = [&](std::size_t q) {
            if (!walls[q].active(t)) return;
            Vec nrm;
            if (walls[q].unbounded() ||
                walls[q].overlap(b.x[body], R, nrm) > -(2.0 * half_skin_[body]) * (1.0 + 1e-9) - 1e-12 * R)
                near.push_back(static_cast<int>(q));
        };
        if (wall_grid_.valid()) {
            wall_grid_.gather(b.x[body], R + 2.0 * half_skin_[body] * (1.0 + 1e-6), grid_cand, seen);
            for (int q : grid_cand) consider(static_cast<std::size_t>(q));
        } else {
            for (std::size_t q = 0; q < walls.size(); ++q) consider(q);
        }
        if (near.empty()) continue;
        for (int k = b.first_sphere[body]; k < b.first_sphere[body + 1]; ++k)
            for (int q : near) {
                const auto& w = walls[q];
                if (!wall_listed(b, k, w, t)) continue;
                while (o < old_walls_.size() &&
                       (old_walls_[o].sphere < k || (old_walls_[o].sphere == k && old_walls_[o].wall < w.id)))
                    ++o;
                Vec xi = Vec::Zero(), xi2 = Vec::Zero();
                if (o < old_walls_.size() && old_walls_[o].wall == w.id && old_walls_[o].sphere == k)
                    xi = old_walls_[o].xi, xi2 = old_walls_[o].xi2;
                out.push_back({k, w.id, xi, xi2});
            }
    }
#pragma omp barrier
#pragma omp single
    wall_contacts.resize(join_offsets(thread_walls_, thread_wall_offset_));
    std::copy(out.begin(), out.end(), wall_contacts.begin() + thread_wall_offset_[th]);
    }
}

}  // namespace rodem
