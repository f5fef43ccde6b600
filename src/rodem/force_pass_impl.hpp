// SPDX-License-Identifier: MIT
// The contact part of Solver<Dim>'s force pass; included by solver_impl.hpp only.
//
// A pass runs block by block (see neighbor_list.hpp). Within a block each listed pair first goes
// through a branch-free candidate sweep; the candidates' contact geometry is then staged body by
// body (the pairs of one first body, then each body's wall contacts), so that the contacts which
// two bodies, or a body and one floor, share in this step are known together before any force is
// computed: they form one compound contact for the normal damping (contact/compound.hpp). Forces
// are added in the order of the lists whatever the staging, so the sums, and the results, do not
// depend on the number of threads.
#pragma once
#include <cstdint>

#include "rodem/contact/compound.hpp"

namespace rodem {

namespace detail {
inline int thread_index() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}
inline int max_threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
}
/// Compound keys: the first body in the high half; the partner (second body and image, or a
/// floor of walls) in the low half.
inline std::uint64_t pair_key(int bi, int bj, int image, int n_images) {
    return (static_cast<std::uint64_t>(bi) << 32) | static_cast<std::uint32_t>(bj * n_images + image);
}
inline std::uint64_t wall_key(int b, int floor) {
    return (static_cast<std::uint64_t>(b) << 32) | (std::uint32_t{1} << 31) | static_cast<std::uint32_t>(floor);
}
}  // namespace detail

template <int Dim>
bool Solver<Dim>::parallel_sweeps() const {
    const auto& B = bodies_;
    const bool big = static_cast<long>(B.mobile.size()) > parallel_threshold || B.n_spheres() > parallel_threshold;
    return big && detail::max_threads() > 1;
}

template <int Dim>
bool Solver<Dim>::pass_parallel() const {
#ifdef _OPENMP
    return neighbors_.n_blocks() > 1 && omp_get_max_threads() > 1;
#else
    return false;
#endif
}

template <int Dim>
void Solver<Dim>::begin_pass(bool kick) {
    // Every body must be in a block, and no contact may come after the blocks (the extras).
    const auto& bbf = neighbors_.block_body_first;
    kick_in_pass_ = kick && neighbors_.n_blocks() >= 1 && bbf.front() == 0 && bbf.back() == bodies_.n_bodies() &&
                    neighbors_.extra_pairs.empty() && neighbors_.extra_walls.empty();
    kicked_ = false;
    blocks_taken_ = 0;
    received_taken_ = 0;
    const int n_blocks = neighbors_.n_blocks();
    // The boundary slots start each pass at zero: the pass that reads a slot zeroes it (see
    // received), and new lists get new zeroed slots.
    if (neighbors_.n_builds != slots_builds_ || slots_.size() != neighbors_.slot_body.size()) {
        slots_.assign(neighbors_.slot_body.size(), Slot{Vec::Zero(), S::zero_angvel()});
        slots_builds_ = neighbors_.n_builds;
    }
    candidates_.resize(neighbors_.pairs.size());
    // Second springs of capsule pairs: the lists keep none when they were built (or loaded)
    // without a non-zero one; all zero then.
    if (has_capsules_ && neighbors_.pair_xi2.size() != neighbors_.pairs.size())
        neighbors_.pair_xi2.assign(neighbors_.pairs.size(), Vec::Zero());
    block_guard_.assign(n_blocks, Guard{});
    if (virial_on_) block_virial_.assign(n_blocks, VirialMat::Zero());
    if (record_contacts) {  // (the lists keep their capacity from pass to pass)
        block_contacts_.resize(n_blocks);
        for (auto& c : block_contacts_) c.clear();
        extra_contacts_.clear();
    }
    if (kick_in_pass_) block_bad_.assign(n_blocks, 0.0);
    // One staging area per thread; they keep their capacity from pass to pass.
    if (static_cast<int>(staging_.size()) < detail::max_threads()) staging_.resize(detail::max_threads());
}

template <int Dim>
void Solver<Dim>::run_pass(double v_max, double spin_max) {
    std::visit(
        [&](const auto& table) {
            using Normal = typename std::decay_t<decltype(table)>::value_type;
            auto pass = [&]<bool F, DampingMassKind DM>() {
                if (has_capsules_)
                    contact_pass<Normal, F, DM, true>(table, v_max, spin_max);
                else
                    contact_pass<Normal, F, DM, false>(table, v_max, spin_max);
            };
            auto with_friction = [&]<DampingMassKind DM>() {
                if (frictional_)
                    pass.template operator()<true, DM>();
                else
                    pass.template operator()<false, DM>();
            };
            switch (damping_mass_) {
                case DampingMassKind::contact: with_friction.template operator()<DampingMassKind::contact>(); break;
                case DampingMassKind::body: with_friction.template operator()<DampingMassKind::body>(); break;
                case DampingMassKind::isolated: with_friction.template operator()<DampingMassKind::isolated>(); break;
            }
        },
        normal_);
}

template <int Dim>
template <class Normal, bool Frictional, DampingMassKind DM, bool Capsules>
void Solver<Dim>::contact_pass(const std::vector<Normal>& table, double v_max, double spin_max) {
    auto& B = bodies_;
    // A pair further apart than this cannot touch within the step's window.
    const double reject_margin = 2.0 * v_max * dt_;
    // Tighter, per pair: a contact's window [delta - dt/2 |delta_dot|, delta + ...] reaches a
    // positive overlap only if the gap g < dt/2 |v_rel| at the contact point, which lies within
    // L/2 + r + g/2 of each centre: g (1 - dt/4 (w_i + w_j)) < dt/2 (bound_i + bound_j), so
    // g < dt/2 (bound_i + bound_j) / (1 - dt/2 spin_max). A pair dropped so is exactly one whose
    // window the law finds empty (the slack covers rounding): the same bits, fewer contacts.
    // A pair that passes but does not overlap is tested again with the relative velocity of
    // the centres, |v_j - v_i| + |w_i| (L_i/2 + r_i) + |w_j| (...), in place of the sum of the
    // bounds (in a flowing bed most near pairs move together).
    const double rot = 0.5 * dt_ * spin_max;
    const double bound_scale = rot < 0.5 ? 0.5 * dt_ / (1.0 - rot) * (1.0 + 1e-9) : 1e150;
    const double* speed_bound = speed_bound_.data();
    const double* spin_bound = spin_bound_.data();
    const double dt = dt_;
    const int nm = n_materials_;
    auto& pairs = neighbors_.pairs;
    Vec* const pair_xi2 = neighbors_.pair_xi2.data();  // (sized when Capsules, see begin_pass)
    auto& walls = neighbors_.wall_contacts;
    const auto& shift = neighbors_.shift;
    // Lees-Edwards: an image across the sheared faces moves relative to the box (vshift); the
    // bounds on the relative speeds grow by that speed (zero without shear: the same bits).
    const auto& vshift = neighbors_.vshift;
    const auto& vshift_norm = neighbors_.vshift_norm;
    const bool sheared = periodic_.shear;
    const bool virial = virial_on_;  // sum the pair forces' moments for the stress (stress.hpp)
    const bool record = record_contacts;
    const int n_blocks = neighbors_.n_blocks();
    const bool kick = kick_in_pass_;
    constexpr int n_images = NeighborList<Dim>::n_images;

    // The contact's force on the second body f (first -> second along n) is added to both
    // bodies: the first always (it is in the running block), the second directly when it is in
    // the same block, else into the pair's slot. bj = -1: a wall.
    auto apply = [&](int bi, int bj, const Vec& ra, const Vec& rb, const Vec& f, Slot* slot)
                     __attribute__((always_inline)) {
        if (!B.fixed[bi]) {
            B.force[bi] -= f;
            B.torque[bi] -= S::cross(ra, f);
        }
        if (bj < 0) return;
        if (slot) {
            slot->f += f;
            slot->tq += S::cross(rb, f);
        } else if (!B.fixed[bj]) {
            B.force[bj] += f;
            B.torque[bj] += S::cross(rb, f);
        }
    };

    // A block's running tally, and the law's coefficients of its last contact: consecutive
    // contacts mostly share the damping mass and R* (equal rods, or a rod and a wall), and
    // then the division and square roots they cost are not redone (same values, same bits).
    struct Tally : Guard {
        int pair = -1;
        double inv_m = 0.0, r_star = 0.0;
        typename Normal::Coeffs cf{};
        double ri = -1.0, rj = -1.0, r_star_ij = 0.0;
        VirialMat virial = VirialMat::Zero();  ///< sum of f (x_j - x_i)^T over its pair contacts [N m]
        std::vector<ContactRecord<Dim>>* record = nullptr;  ///< where its contacts are listed, if they are
    };

    // The force of one contact (see Touch for the arguments), with the inverse mass [1/kg] its
    // damping is tuned to.
    auto force = [&](int pair, double r_star, double delta, double delta_dot, const Vec& n, const Vec& v_rel,
                     int bi, int bj, int si, int sj, const Vec& ra, const Vec& rb, Vec& xi, Slot* slot, double inv_m,
                     Tally& g) __attribute__((always_inline)) {
        const Normal& law = table[pair];
        if (pair != g.pair || inv_m != g.inv_m || r_star != g.r_star)
            g.pair = pair, g.inv_m = inv_m, g.r_star = r_star, g.cf = law.coeffs(1.0 / inv_m, r_star);
        const NormalResult nr = law.force(delta, delta_dot, dt, g.cf);
        if (nr.active == 0.0) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
        ++g.active;
        Vec f = nr.force * n;
        if constexpr (Frictional) {
            const PairFriction& fr = friction_[pair];
            if (fr.mu > 0.0) {
                const Vec v_t = v_rel - v_rel.dot(n) * n;
                // The law's own stiffness and damping at this overlap (no second evaluation).
                const double k_t = fr.kt_ratio * nr.stiffness;
                const double gamma_t = fr.gt_ratio > 0.0 ? fr.gt_ratio * nr.damping * nr.damping_scale : 0.0;
                f += CundallStrack::force(xi, n, v_t, k_t, gamma_t, fr.mu, nr.force, dt, nr.active);
            }
        }
        apply(bi, bj, ra, rb, f, slot);
        if (g.record) {
            const Vec fn = nr.force * n;
            g.record->push_back({bi, bj, si, sj, delta, Vec(B.x[bi] + ra), n, fn, Vec(f - fn)});
        }
        // The branch vector x_j - x_i (j's image) is ra - rb: the contact point cancels.
        if (virial && bj >= 0) g.virial.noalias() += f * (ra - rb).transpose();
    };
    auto resolve = [&](Touch& t, double inv_m, Tally& g) __attribute__((always_inline)) {
        force(t.pair, t.r_star, t.delta, t.delta_dot, t.n, t.v_rel, t.bi, t.bj, t.si, t.sj, t.ra, t.rb, *t.xi, t.slot,
              inv_m, g);
    };

    // Shared by sphere-sphere and sphere-wall: contact point velocities and the contact's own
    // inverse mass; the contact is staged when its window reaches a positive overlap (else the
    // law gives no force: its spring is forgotten at once). Without compound contacts (body or
    // isolated damping mass) the force follows at once. xj_body is the second
    // body's centre in the image of the contact (unused for a wall).
    auto stage = [&](Staging& st, int bi, int bj, int si, int sj, const Vec& xj_body, const Vec& vj_image,
                     const Vec& c, const Vec& n, double delta, double r_star, double r_guard, int pair,
                     std::uint64_t key, Vec& xi, Slot* slot, Tally& g) __attribute__((always_inline)) {
        const Vec ra = c - B.x[bi];
        // Fixed bodies keep zero predicted velocities and inverse inertia: no branch needed.
        const Vec va = v_pred_[bi] + S::cross(w_pred_[bi], ra);
        Vec rb = Vec::Zero(), vb = Vec::Zero();
        if (bj >= 0) {
            rb = c - xj_body;
            vb = v_pred_[bj] + S::cross(w_pred_[bj], rb);
            if (sheared) vb += vj_image;
        }
        const Vec v_rel = vb - va;
        const double delta_dot = -v_rel.dot(n);
        double inv_m = B.inv_mass[bi] + (bj >= 0 ? B.inv_mass[bj] : 0.0);
        if constexpr (DM != DampingMassKind::body) {
            inv_m += S::rotational_compliance(B.inv_inertia_world[bi], ra, n);
            if (bj >= 0) inv_m += S::rotational_compliance(B.inv_inertia_world[bj], rb, n);
        }
        if (delta > g.ratio * 2.0 * r_guard) g.ratio = delta / (2.0 * r_guard), g.body = bi;
        if constexpr (DM != DampingMassKind::contact) {
            (void)st, (void)key;
            force(pair, r_star, delta, delta_dot, n, v_rel, bi, bj, si, sj, ra, rb, xi, slot, inv_m, g);
        } else {
            if (delta + 0.5 * dt * std::abs(delta_dot) <= 0.0) {
                if constexpr (Frictional) xi = Vec::Zero();
                return;
            }
            st.touches.push_back(
                {c, n, ra, rb, v_rel, delta, delta_dot, r_star, inv_m, 0.0, bi, bj, pair, 0, si, sj, key, &xi, slot});
        }
    };

    // Resolves the staged contacts in their order, each with its compound contact's damping
    // mass when it shares one (contact/compound.hpp), else with its own.
    auto flush = [&](Staging& st, Tally& g) __attribute__((always_inline)) {
        auto& ts = st.touches;
        if (ts.size() == 1) {
            resolve(ts[0], ts[0].inv_m, g);
        } else if (!ts.empty()) {
            group_touches(st, table);
            for (Touch& t : ts) {
                const auto& cg = st.groups[t.group];
                resolve(t, cg.inv_mass > 0.0 ? cg.member_inv_mass(t.weight) : t.inv_m, g);
            }
        }
        ts.clear();
    };

    // One sphere-sphere (or capsule) contact between points xa (on sphere i) and xb (on j's
    // image nearest i).
    auto pair_contact = [&](Staging& st, const PairContact<Dim>& p, const Vec& xa, const Vec& xb, const Vec& sh,
                            Vec& xi, Slot* slot, Tally& g) __attribute__((always_inline)) {
        const Vec d = xb - xa;
        const double ri = B.sphere_r[p.i], rj = B.sphere_r[p.j];
        const double rs = ri + rj;
        const double reach = rs + reject_margin + dt * vshift_norm[p.image];
        const double dist2 = d.squaredNorm();
        if (dist2 >= reach * reach) {
            // Not touching: the spring is forgotten (written only when it holds something, so
            // idle pairs do not dirty their cache lines).
            if constexpr (Frictional)
                if (xi.squaredNorm() != 0.0) xi = Vec::Zero();
            return;
        }
        const double dist = std::sqrt(dist2);
        if (dist > rs) {
            const double rel = (v_pred_[p.bj] + vshift[p.image] - v_pred_[p.bi]).norm() + spin_bound[p.bi] + spin_bound[p.bj];
            if (dist - rs >= rs * 1e-12 + bound_scale * rel) {
                if constexpr (Frictional) xi = Vec::Zero();
                return;
            }
        }
        const Vec n = d * (1.0 / dist);
        const double delta = rs - dist;
        const Vec c = xa + (ri - 0.5 * delta) * n;
        if (ri != g.ri || rj != g.rj) g.ri = ri, g.rj = rj, g.r_star_ij = ri * rj / rs;
        const double r_star = g.r_star_ij;
        stage(st, p.bi, p.bj, p.i, p.j, Vec(B.x[p.bj] + sh), vshift[p.image], c, n, delta, r_star, std::min(ri, rj),
              B.material[p.bi] * nm + B.material[p.bj], detail::pair_key(p.bi, p.bj, p.image, n_images), xi, slot,
              g);
    };
    auto wall_contact = [&](Staging& st, const Wall<Dim>& w, int sphere, const Vec& x, Vec& xi, Tally& g)
                            __attribute__((always_inline)) {
        Vec n;
        const double r = B.sphere_r[sphere];
        const double delta = w.overlap(x, r, n);
        const int b = B.sphere_body[sphere];
        // (The walls stand still: the body's own bound is the relative speed's, as for a pair.)
        if (delta <= -reject_margin || -delta >= r * 1e-12 + bound_scale * speed_bound[b] ||
            (w.has_seam && w.defers(x, walls_, t_))) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
        const Vec c = x - (r - 0.5 * delta) * n;
        // The sphere's body is the first body and the wall (-1) the second, so the normal passed
        // points from the sphere into the wall.
        stage(st, b, -1, sphere, static_cast<int>(&w - walls_.data()), Vec::Zero(), Vec::Zero(), c, Vec(-n), delta, r,
              r, B.material[b] * nm + w.material,
              detail::wall_key(b, w.floor_id()), xi, nullptr, g);
    };

    auto one_pair_at = [&](Staging& st, PairContact<Dim>& p, Vec* xi2, Tally& g) __attribute__((always_inline)) {
        Slot* const slot = p.slot >= 0 ? &slots_[p.slot] : nullptr;  // (zero at the start of the pass)
        const Vec& sh = shift[p.image];
        if constexpr (Capsules) {
            const double ha = B.sphere_half_length[p.i], hb = B.sphere_half_length[p.j];
            if (ha > 0.0 || hb > 0.0) {
                const Vec ua = (2.0 * ha) * B.a[p.bi], ub = (2.0 * hb) * B.a[p.bj];
                const Vec xj = B.sphere_x[p.j] + sh;
                Vec ca[2], cb[2];
                const int mc =
                    geometry::segment_contacts(Vec(B.sphere_x[p.i] - 0.5 * ua), ua, Vec(xj - 0.5 * ub), ub, ca, cb);
                pair_contact(st, p, ca[0], cb[0], sh, p.xi, slot, g);
                if (mc == 2)
                    pair_contact(st, p, ca[1], cb[1], sh, *xi2, slot, g);
                else if constexpr (Frictional)
                    *xi2 = Vec::Zero();
                return;
            }
        }
        pair_contact(st, p, B.sphere_x[p.i], Vec(B.sphere_x[p.j] + sh), sh, p.xi, slot, g);
    };
    auto one_wall_at = [&](Staging& st, WallContact<Dim>& wc, Tally& g) __attribute__((always_inline)) {
        const Wall<Dim>& w = walls_[wc.wall];
        if (!w.active(t_)) return;
        if constexpr (Capsules) {
            const double h = B.sphere_half_length[wc.sphere];
            if (h > 0.0) {
                const int b = B.sphere_body[wc.sphere];
                Vec c[2];
                const int mc = w.core_points(Vec(B.sphere_x[wc.sphere] - h * B.a[b]), Vec((2.0 * h) * B.a[b]), c);
                wall_contact(st, w, wc.sphere, c[0], wc.xi, g);
                if (mc == 2)
                    wall_contact(st, w, wc.sphere, c[1], wc.xi2, g);
                else if constexpr (Frictional)
                    wc.xi2 = Vec::Zero();
                return;
            }
        }
        wall_contact(st, w, wc.sphere, B.sphere_x[wc.sphere], wc.xi, g);
    };

    const auto& bp = neighbors_.block_pair_first;
    const auto& bw = neighbors_.block_wall_first;
    const auto& bs = neighbors_.block_slot_first;
    const auto& slot_body = neighbors_.slot_body;
    // Most listed pairs do not touch: a tight first sweep (no unpredictable branch) keeps the
    // candidates, in pair order, and the contact sweep visits only those. Boundary slots of
    // pairs left out are zeroed here.
    auto own = [&](int k) {
        // A local tally, stored once: neighbouring blocks' guards share cache lines, and two
        // threads bumping them on every contact would bounce the line between the cores.
        Tally g;
        if (record) g.record = &block_contacts_[k];
        Staging& st = staging_[detail::thread_index()];
        int* cand = candidates_.data() + bp[k];
        long nc = 0;
#ifdef RODEM_PASS_CYCLES
        const auto c0 = __builtin_ia32_rdtsc();
#endif
        for (long m = bp[k]; m < bp[k + 1]; ++m) {
            auto& p = pairs[m];
            const Vec d = B.sphere_x[p.j] + shift[p.image] - B.sphere_x[p.i];
            const double rs = B.sphere_r[p.i] + B.sphere_r[p.j];
            const double vs = vshift_norm[p.image];
            double reach = std::min(rs + reject_margin + dt * vs,
                                    rs * (1.0 + 1e-12) + bound_scale * (speed_bound[p.bi] + speed_bound[p.bj] + vs));
            double cores = 0.0;
            if constexpr (Capsules) {
                cores = B.sphere_half_length[p.i] + B.sphere_half_length[p.j];
                reach += cores;
            }
            const bool near = d.squaredNorm() < reach * reach;
            cand[nc] = static_cast<int>(m);
            nc += near;
            // A spring left by a contact that ended is forgotten. One branch, rarely taken (most
            // pairs are neither near nor hold a spring): branching on `near` itself was
            // mispredicted for about every tenth pair.
            if constexpr (Frictional) {
                if (static_cast<int>(!near) & static_cast<int>(p.xi.squaredNorm() != 0.0)) p.xi = Vec::Zero();
                if constexpr (Capsules)
                    if (!near && cores > 0.0 && pair_xi2[m].squaredNorm() != 0.0) pair_xi2[m] = Vec::Zero();
            }
        }
#ifdef RODEM_PASS_CYCLES
        const auto c1 = __builtin_ia32_rdtsc();
#endif
        // The pairs of one first body are consecutive (the lists are in sphere order), and so
        // are the wall contacts of one body: each run is staged whole, then resolved.
        int run = -1;
        for (long c = 0; c < nc; ++c) {
            const long m = cand[c];
            if (pairs[m].bi != run) flush(st, g), run = pairs[m].bi;
            one_pair_at(st, pairs[m], Capsules ? pair_xi2 + m : nullptr, g);
        }
        flush(st, g);
#ifdef RODEM_PASS_CYCLES
        const auto c2 = __builtin_ia32_rdtsc();
#endif
        run = -1;
        for (long m = bw[k]; m < bw[k + 1]; ++m) {
            const int b = B.sphere_body[walls[m].sphere];
            if (b != run) flush(st, g), run = b;
            one_wall_at(st, walls[m], g);
        }
        flush(st, g);
#ifdef RODEM_PASS_CYCLES
        detail::pass_cycles.add(c1 - c0, c2 - c1, __builtin_ia32_rdtsc() - c2, bp[k + 1] - bp[k], nc);
#endif
        block_guard_[k] = g;
        if (virial) block_virial_[k] = g.virial;
    };
    auto received = [&](int k) {
        // Each slot is zeroed once read, by the thread that reads it: ready for the next pass
        // (zeroed by another thread, e.g. before the pass, its cache line would cross between
        // the cores once more per step; zeroed in the candidate sweep, a branch per pair).
        for (int e = bs[k]; e < bs[k + 1]; ++e) {
            const int b = slot_body[e];
            if (!B.fixed[b]) {
                B.force[b] += slots_[e].f;
                B.torque[b] += slots_[e].tq;
            }
            slots_[e] = {Vec::Zero(), S::zero_angvel()};
        }
        if (kick) {  // the block's bodies now have all their forces
            const auto& bbf = neighbors_.block_body_first;
            double bad = 0.0;
            for (int b = bbf[k]; b < bbf[k + 1]; ++b)
                if (!B.fixed[b]) bad = std::max(bad, closing_kick(b));
            block_bad_[k] = bad;
        }
    };
    // Run by every thread of a team (the worksharing loops share the blocks out) or by one
    // thread alone (they run whole): each block's sums are the same whichever thread runs it.
    // Two threads take the blocks from the two ends (detail::two_ended), other team sizes
    // statically: either way a thread mostly gets the blocks whose bodies it just moved in
    // the sweep (in body order), so they are still in its cache.
    if (detail::two_ended(n_blocks, blocks_taken_, own)) {
#pragma omp barrier
    } else {
#pragma omp for schedule(static)
        for (int k = 0; k < n_blocks; ++k) own(k);
    }
    // The same for the slots and closing kicks: each thread takes up from its own end again,
    // i.e. mostly the blocks it has just computed.
    if (detail::two_ended(n_blocks, received_taken_, received)) {
#pragma omp barrier
    } else {
#pragma omp for schedule(static)
        for (int k = 0; k < n_blocks; ++k) received(k);
    }
#pragma omp single nowait
    {
    // Contacts of bodies added since the last build, after the blocks, on one thread.
    // They come in no body order: each list is staged whole (the compound keys name both
    // bodies).
    Tally extra;
    if (record) extra.record = &extra_contacts_;
    Staging& st = staging_[detail::thread_index()];
    for (std::size_t e = 0; e < neighbors_.extra_pairs.size(); ++e)
        one_pair_at(st, neighbors_.extra_pairs[e], &neighbors_.extra_xi2[e], extra);
    flush(st, extra);
    for (auto& wc : neighbors_.extra_walls) one_wall_at(st, wc, extra);
    flush(st, extra);
    Guard total;
    for (const Guard& g : block_guard_) {  // block order: independent of the threads
        total.active += g.active;
        if (g.ratio > total.ratio) total.ratio = g.ratio, total.body = g.body;
    }
    total.active += extra.active;
    if (extra.ratio > total.ratio) total.ratio = extra.ratio, total.body = extra.body;
    n_active_ = total.active;
    if (virial) {
        pair_virial_ = VirialMat::Zero();
        for (const auto& v : block_virial_) pair_virial_ += v;  // block order, as above
        pair_virial_ += extra.virial;
    }
    if (record) {
        contacts_.clear();
        for (const auto& c : block_contacts_) contacts_.insert(contacts_.end(), c.begin(), c.end());
        contacts_.insert(contacts_.end(), extra_contacts_.begin(), extra_contacts_.end());
    }
    max_overlap_ratio_ = total.ratio;
    max_overlap_body_ = total.body;
    if (kick) {
        kick_bad_ = 0.0;
        for (double b : block_bad_) kick_bad_ = std::max(kick_bad_, b);
        kicked_ = true;
    }
    }  // single (the end of the team's region is the barrier after it)
}

template <int Dim>
template <class Normal>
void Solver<Dim>::group_touches(Staging& st, const std::vector<Normal>& table) const {
    const auto& B = bodies_;
    auto& groups = st.groups;
    auto& ts = st.touches;
    groups.clear();
    // Partners first: most of a body's contacts are each the only one with their partner, and
    // those need no stiffness weight.
    for (int m = 0; m < static_cast<int>(ts.size()); ++m) {
        Touch& t = ts[m];
        // A body's contacts with one partner mostly come together: search from the last group.
        int k = static_cast<int>(groups.size()) - 1;
        while (k >= 0 && groups[k].key != t.key) --k;
        if (k < 0) {
            k = static_cast<int>(groups.size());
            groups.emplace_back();
            groups[k].key = t.key;
            groups[k].first = m;
        }
        ++groups[k].members;
        t.group = k;
    }
    if (groups.size() == ts.size()) return;
    for (Touch& t : ts) {
        Compound<Dim>& cg = groups[t.group];
        if (cg.members < 2) continue;
        t.weight = table[t.pair].compound_weight(t.delta, t.delta + 0.5 * dt_ * std::abs(t.delta_dot), t.r_star);
        cg.add(t.weight, t.c, t.n);
    }
    for (auto& cg : groups) {
        if (cg.members < 2 || !cg.coherent()) continue;  // (inv_mass 0: each contact alone)
        const Touch& t = ts[cg.first];
        if (t.bj >= 0)
            cg.finish(B.inv_mass[t.bi], B.inv_mass[t.bj], B.inv_inertia_world[t.bi], B.x[t.bi],
                      &B.inv_inertia_world[t.bj], Vec(t.c - t.rb));
        else
            cg.finish(B.inv_mass[t.bi], 0.0, B.inv_inertia_world[t.bi], B.x[t.bi], nullptr, Vec::Zero());
    }
}

}  // namespace rodem
