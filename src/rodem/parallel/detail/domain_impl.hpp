// SPDX-License-Identifier: MIT
// Domain<Dim>'s phases (parallel/domain.hpp), compiled with the solver (instantiate_2d.cpp,
// instantiate_3d.cpp): only the library includes it.
#pragma once
#include <fmt/format.h>

#include <cmath>

#include "rodem/parallel/domain.hpp"

namespace rodem {

namespace detail {
template <class T>
void put_raw(std::string& out, const T& v) {
    static_assert(std::is_trivially_copyable_v<T> || std::is_standard_layout_v<T>);  // (as ByteWriter: Eigen's fixed sizes)
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
T get_raw(std::string_view in, std::size_t& pos) {
    T v;
    std::memcpy(reinterpret_cast<void*>(&v), in.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
}
}  // namespace detail

template <int Dim>
void Domain<Dim>::set_reach(const Solver<Dim>& s, double half_skin_max) {
    const auto& B = s.bodies_;
    double body_reach = 0.0;
    for (int k = 0; k < B.n_spheres(); ++k)
        body_reach = std::max(body_reach, std::abs(B.sphere_offset[k]) + B.sphere_r[k] + B.sphere_half_length[k]);
    body_reach = comm_.max(body_reach);
    // Pairs across sheared faces are listed within the shear margin more.
    const double margin = s.periodic_.shear ? s.neighbors_.shear_margin : 0.0;
    reach_ = (2.0 * body_reach + 2.0 * half_skin_max + margin) * (1.0 + 1e-9);
}

namespace detail {
/// Indices grouped by key in their order (a counting sort): keys[m] < n_keys, or -1 to leave m out.
inline void group_by_key(const std::vector<int>& keys, const std::vector<int>& index, int n_keys,
                         std::vector<int>& first, std::vector<int>& grouped) {
    first.assign(static_cast<std::size_t>(n_keys) + 1, 0);
    for (int key : keys)
        if (key >= 0) ++first[key + 1];
    for (int k = 0; k < n_keys; ++k) first[k + 1] += first[k];
    grouped.resize(static_cast<std::size_t>(first[n_keys]));
    std::vector<int> at(first.begin(), first.end() - 1);
    for (std::size_t m = 0; m < keys.size(); ++m)
        if (keys[m] >= 0) grouped[at[keys[m]]++] = index[m];
}
}  // namespace detail

template <int Dim>
typename Domain<Dim>::BodySprings Domain<Dim>::springs_by_body(const Solver<Dim>& s) {
    const auto& L = s.neighbors_;
    const auto& B = s.bodies_;
    // By the first sphere's body (the lower id; its spring is oriented from it): a pair's bodies
    // are rewritten at builds only, its spheres also when bodies are removed (NeighborList::remap).
    // Grouped once per share: a body's package then costs its own contacts, not the lists'.
    std::vector<int> keys, index;
    auto held = [](const Vec& xi, const Vec& xi2) { return xi.squaredNorm() != 0.0 || xi2.squaredNorm() != 0.0; };
    const bool two = !L.pair_xi2.empty();
    for (std::size_t m = 0; m < L.pairs.size(); ++m) {
        const auto& p = L.pairs[m];
        keys.push_back(held(p.xi, two ? L.pair_xi2[m] : Vec(Vec::Zero())) ? B.sphere_body[p.i] : -1);
        index.push_back(static_cast<int>(m));
    }
    for (std::size_t m = 0; m < L.extra_pairs.size(); ++m) {
        keys.push_back(held(L.extra_pairs[m].xi, L.extra_xi2[m]) ? B.sphere_body[L.extra_pairs[m].i] : -1);
        index.push_back(-1 - static_cast<int>(m));
    }
    BodySprings out;
    detail::group_by_key(keys, index, B.n_bodies(), out.pair_first, out.pairs);
    keys.clear(), index.clear();
    for (const auto* list : {&L.wall_contacts, &L.extra_walls})
        for (std::size_t m = 0; m < list->size(); ++m) {
            const auto& w = (*list)[m];
            keys.push_back(held(w.xi, w.xi2) ? B.sphere_body[w.sphere] : -1);
            index.push_back(list == &L.wall_contacts ? static_cast<int>(m) : -1 - static_cast<int>(m));
        }
    detail::group_by_key(keys, index, B.n_bodies(), out.wall_first, out.walls);
    return out;
}

template <int Dim>
void Domain<Dim>::pack(const Solver<Dim>& s, int b, bool owned, double half_skin, const BodySprings& springs,
                       std::string& out) {
    using detail::put_raw;
    const auto& B = s.bodies_;
    const auto& L = s.neighbors_;
    const std::size_t start = out.size();
    put_raw(out, std::uint32_t{0});  // the package's length, written at the end
    put_raw(out, B.id[b]);
    put_raw(out, static_cast<char>(owned));
    put_raw(out, half_skin);
    Bodies<Dim>::each_body_field(B, [&](const auto& f) { put_raw(out, f[b]); });
    s.each_solver_body_field([&](const auto& f) { put_raw(out, f[b]); });
    const int k0 = B.first_sphere[b], k1 = B.first_sphere[b + 1];
    for (int k = k0; k < k1; ++k) Bodies<Dim>::each_sphere_field(B, [&](const auto& f) { put_raw(out, f[k]); });
    // Springs of its contacts with later bodies, and with the walls.
    put_raw(out, springs.pair_first[b + 1] - springs.pair_first[b]);
    for (int n = springs.pair_first[b]; n < springs.pair_first[b + 1]; ++n) {
        const int m = springs.pairs[n];
        const auto& p = m >= 0 ? L.pairs[m] : L.extra_pairs[-1 - m];
        const Vec xi2 = m >= 0 ? (L.pair_xi2.empty() ? Vec(Vec::Zero()) : L.pair_xi2[m]) : L.extra_xi2[-1 - m];
        const int i = p.i, j = p.j;
        const int bj = B.sphere_body[j];
        put_raw(out, PairSpring{B.id[b], i - k0, B.id[bj], j - B.first_sphere[bj], p.xi, xi2});
    }
    put_raw(out, springs.wall_first[b + 1] - springs.wall_first[b]);
    for (int n = springs.wall_first[b]; n < springs.wall_first[b + 1]; ++n) {
        const int m = springs.walls[n];
        const auto& w = m >= 0 ? L.wall_contacts[m] : L.extra_walls[-1 - m];
        put_raw(out, WallSpring{w.sphere - k0, w.wall, w.xi, w.xi2});
    }
    const auto bytes = static_cast<std::uint32_t>(out.size() - start - sizeof(std::uint32_t));
    std::memcpy(out.data() + start, &bytes, sizeof(bytes));
}

template <int Dim>
void Domain<Dim>::unpack(Solver<Dim>& s, std::string_view in, std::size_t& pos, std::vector<double>& half_skins,
                         std::vector<PairSpring>& pair_springs, std::vector<WallSpring>& wall_springs) {
    using detail::get_raw;
    auto& B = s.bodies_;
    const int b = B.n_bodies();
    pos += sizeof(int);  // (the id, read again with the fields)
    const bool owned = get_raw<char>(in, pos) != 0;
    half_skins.push_back(get_raw<double>(in, pos));
    Bodies<Dim>::each_body_field(B, [&](auto& f) {
        f.push_back(get_raw<typename std::decay_t<decltype(f)>::value_type>(in, pos));
    });
    s.each_solver_body_field([&](auto& f) {
        f.push_back(get_raw<typename std::decay_t<decltype(f)>::value_type>(in, pos));
    });
    if (!owned) B.fixed[b] = B.fixed[b] == 1 ? 3 : 2;
    for (int k = 0; k < B.shape[b].N; ++k)
        Bodies<Dim>::each_sphere_field(B, [&](auto& f) {
            f.push_back(get_raw<typename std::decay_t<decltype(f)>::value_type>(in, pos));
        });
    for (int k = B.first_sphere[b]; k < B.n_spheres(); ++k) B.sphere_body[k] = b;
    B.first_sphere.push_back(B.n_spheres());
    if (B.fixed[b] == 0) B.mobile.push_back(b);
    const int n_pairs = get_raw<int>(in, pos);
    for (int m = 0; m < n_pairs; ++m) pair_springs.push_back(get_raw<PairSpring>(in, pos));
    const int n_walls = get_raw<int>(in, pos);
    for (int m = 0; m < n_walls; ++m) {
        WallSpring w = get_raw<WallSpring>(in, pos);
        w.k += B.first_sphere[b];
        wall_springs.push_back(w);
    }
}

template <int Dim>
void Domain<Dim>::install(Solver<Dim>& s, const std::vector<PairSpring>& ps, const std::vector<WallSpring>& ws) {
    const auto& B = s.bodies_;
    auto sphere_of = [&](int id, int k) {
        const auto it = std::lower_bound(B.id.begin(), B.id.end(), id);
        if (it == B.id.end() || *it != id) return -1;
        return B.first_sphere[it - B.id.begin()] + k;
    };
    std::vector<std::pair<PairContact<Dim>, Vec>> pairs;
    bool two = false;
    for (const auto& p : ps) {
        const int i = sphere_of(p.id_i, p.k_i), j = sphere_of(p.id_j, p.k_j);
        if (i < 0 || j < 0) continue;
        pairs.push_back({PairContact<Dim>{i, j, p.xi, B.sphere_body[i], B.sphere_body[j], 0, -1}, p.xi2});
        two = two || p.xi2.squaredNorm() != 0.0;
    }
    std::sort(pairs.begin(), pairs.end(),
              [](const auto& a, const auto& c) { return a.first.i < c.first.i || (a.first.i == c.first.i && a.first.j < c.first.j); });
    std::vector<PairContact<Dim>> list;
    std::vector<Vec> list2;
    for (const auto& [p, xi2] : pairs) {
        list.push_back(p);
        if (two) list2.push_back(xi2);
    }
    std::vector<WallContact<Dim>> walls;
    for (const auto& w : ws) walls.push_back({w.k, w.wall, w.xi, w.xi2});
    std::sort(walls.begin(), walls.end(),
              [](const auto& a, const auto& c) { return a.sphere < c.sphere || (a.sphere == c.sphere && a.wall < c.wall); });
    s.neighbors_.install_springs(std::move(list), std::move(list2), std::move(walls));
}

template <int Dim>
void Domain<Dim>::rebalance(Solver<Dim>& s, bool always) {
    const auto& B = s.bodies_;
    std::vector<Point> points;
    std::vector<double> weights;
    std::vector<long> ids;
    double mine = 0.0;
    // The cost of a body: its contacts computed here, as the force blocks weigh them (a pair's
    // test 1, a touching contact 9), and the sweeps over it, about 2 a sphere (the silo's
    // profile: the kick-drift sweep a fifth of the contact pass, whose work is some 10 per
    // sphere). The lists are the last build's, on these bodies.
    std::vector<double> contacts(B.n_bodies(), 0.0);
    s.neighbors_.each_load(B, s.walls_, [&](int k, long w) { contacts[k] += static_cast<double>(w); });
    for (int b = 0; b < B.n_bodies(); ++b) {
        if (B.fixed[b] >= 2) continue;
        const double w = 1.0 + 2.0 * B.shape[b].N + contacts[b];
        points.push_back(detail::point_of<Dim>(B.x[b]));
        weights.push_back(w);
        ids.push_back(B.id[b]);
        mine += w;
    }
    if (!always && partition_.imbalance(comm_, mine) <= imbalance) return;
    partition_.balance(comm_, points, weights, ids);
}

}  // namespace rodem

#include "rodem/parallel/detail/domain_census.hpp"
#include "rodem/parallel/detail/domain_share.hpp"
