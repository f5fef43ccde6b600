// SPDX-License-Identifier: MIT
// NeighborList<Dim>'s state for checkpoints: the lists with their springs, the reference
// positions and skins of the last build, the blocks. Restoring them makes the next rebuilds
// happen at the same steps, so a restart continues bit for bit. Records are written field by
// field: their padding bytes are not state (2D: the two ints before a 16-byte aligned vector)
// and must not make equal states differ. Included by neighbor_list.cpp only.
#pragma once
#include <stdexcept>

#include "rodem/io/state_bytes.hpp"
#include "rodem/neighbor/neighbor_list.hpp"

namespace rodem {

template <int Dim>
void NeighborList<Dim>::save(ByteWriter& out, bool with_bodies) const {
    if (!with_bodies) {  // (lists never built, at this build's box and time)
        NeighborList none;
        none.built_hi = built_hi, none.built_t = built_t;
        none.save(out);
        return;
    }
    save_lists(out, pairs, pair_xi2, wall_contacts);
    save_lists(out, extra_pairs, extra_xi2, extra_walls);
    out.put(n_built_spheres_);
    out.put(built_x_);
    out.put(built_a_);
    out.put(reach_);
    out.put(half_skin_);
    out.put(block_body_first), out.put(block_pair_first), out.put(block_wall_first);
    out.put(block_slot_first), out.put(slot_body);
    out.put(stale_);  // (n_builds is not state: a restart counts its own builds)
    out.put(built_hi), out.put(built_t), out.put(springs_only);
}

template <int Dim>
void NeighborList<Dim>::load(ByteReader& in) {
    load_lists(in, pairs, pair_xi2, wall_contacts);
    pair_first_valid_ = false;
    extra_pairs.clear(), extra_xi2.clear(), extra_walls.clear();
    load_lists(in, extra_pairs, extra_xi2, extra_walls);
    extra_xi2.resize(extra_pairs.size(), Vec::Zero());
    in.get(n_built_spheres_);
    grid_valid_ = false;  // the cell grid is not state: additions scan linearly until the next build
    in.get(built_x_);
    in.get(built_a_);
    in.get(reach_);
    in.get(half_skin_);
    if (half_skin_.size() != reach_.size()) throw std::runtime_error("state has a bad list of skins");
    if (!built_x_.empty() && built_x_.size() != reach_.size())  // (the lists are current only then)
        throw std::runtime_error("state has bad build positions");
    for (double h : half_skin_)
        if (!(h >= 0.0) || !std::isfinite(h)) throw std::runtime_error("state has a bad skin");
    derive_half_skins();
    in.get(block_body_first), in.get(block_pair_first), in.get(block_wall_first);
    in.get(block_slot_first), in.get(slot_body);
    in.get(stale_);
    springs_alone_ = stale_;  // (a stale state's lists carry springs to the next build only)
    n_builds = 0;               // (a restart counts its own: its first build renumbers the bodies)
    in.get(built_hi), in.get(built_t), in.get(springs_only);
    if (!built_hi.allFinite() || !std::isfinite(built_t) || (springs_only != 0 && springs_only != 1))
        throw std::runtime_error("state has a bad build reference");
    if (springs_only && (built_x_.size() != reach_.size() || !block_body_first.empty()))
        throw std::runtime_error("state has a bad build reference");
    for (const auto& p : pairs)
        if (p.image < 0 || p.image >= n_images) throw std::runtime_error("state has a bad pair image");
    for (const auto& p : extra_pairs)
        if (p.image != 0) throw std::runtime_error("state has a bad pair image");
    set_shifts();
}

template <int Dim>
void NeighborList<Dim>::save_lists(ByteWriter& out, const std::vector<PairContact<Dim>>& ps,
                                   const std::vector<Vec>& xi2, const std::vector<WallContact<Dim>>& ws) {
    // (The format keeps a second spring per pair, zero where none is held.)
    out.put(static_cast<std::uint64_t>(ps.size()));
    for (std::size_t m = 0; m < ps.size(); ++m) {
        const auto& p = ps[m];
        out.put(p.i), out.put(p.j), out.put(p.xi), out.put(xi2.empty() ? Vec(Vec::Zero()) : xi2[m]), out.put(p.bi),
            out.put(p.bj), out.put(p.image), out.put(p.slot);
    }
    out.put(static_cast<std::uint64_t>(ws.size()));
    for (const auto& w : ws) out.put(w.sphere), out.put(w.wall), out.put(w.xi), out.put(w.xi2);
}

template <int Dim>
void NeighborList<Dim>::load_lists(ByteReader& in, std::vector<PairContact<Dim>>& ps, std::vector<Vec>& xi2,
                                   std::vector<WallContact<Dim>>& ws) {
    // Counts against the bytes left, before any allocation (a product could wrap).
    auto count = [&](std::size_t record) {
        std::uint64_t n = 0;
        in.get(n);
        if (n > (in.bytes.size() - in.pos) / record) throw std::runtime_error("checkpoint is truncated or corrupt");
        return n;
    };
    std::uint64_t n = count(6 * sizeof(int) + 2 * sizeof(Vec));
    ps.resize(n);
    xi2.resize(n);
    bool any = false;
    for (std::size_t m = 0; m < n; ++m) {
        auto& p = ps[m];
        in.get(p.i), in.get(p.j), in.get(p.xi), in.get(xi2[m]), in.get(p.bi), in.get(p.bj), in.get(p.image),
            in.get(p.slot);
        any = any || xi2[m].squaredNorm() != 0.0;
    }
    if (!any) xi2.clear();
    n = count(2 * sizeof(int) + 2 * sizeof(Vec));
    ws.resize(n);
    for (auto& w : ws) in.get(w.sphere), in.get(w.wall), in.get(w.xi), in.get(w.xi2);
}

}  // namespace rodem
