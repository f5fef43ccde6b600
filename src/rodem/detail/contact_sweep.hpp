// SPDX-License-Identifier: MIT
// ContactSweep: the loop over the listed contacts of a force pass, written once (HOOMD's
// PotentialPair: the loop, with the force of one contact left to an evaluator, here
// contact/kernel.hpp). Included by solver_impl.hpp only.
//
// Within a block each listed pair first goes through a branch-free candidate sweep; the
// candidates' contact geometry is then staged body by body (the pairs of one first body, then
// each body's wall contacts), so that the contacts which two bodies, or a body and one floor,
// share in this step are known together before any force is computed: they form one compound
// contact for the normal damping (contact/compound.hpp). Forces are added in exact sums
// (exact_sum.hpp): the results do not depend on the order of the contacts, the number of threads,
// or the bodies' layout.
#pragma once
#include <cmath>
#include <cstdint>

#include "rodem/contact/damping_mass.hpp"
#include "rodem/contact/kernel.hpp"
#include "rodem/detail/closing_kick.hpp"
#include "rodem/force_pass.hpp"

namespace rodem {

namespace detail {
/// Compound keys: the first body in the high half; the partner (second body and image, or a
/// floor of walls) in the low half.
inline std::uint64_t pair_key(int bi, int bj, int image, int n_images) {
    return (static_cast<std::uint64_t>(bi) << 32) | static_cast<std::uint32_t>(bj * n_images + image);
}
inline std::uint64_t wall_key(int b, int floor) {
    return (static_cast<std::uint64_t>(b) << 32) | (std::uint32_t{1} << 31) | static_cast<std::uint32_t>(floor);
}
}  // namespace detail

/// What a force pass reads of the solver and where it writes (the bodies' sums, the lists'
/// springs, the pass's outputs): the solver hands one to each pass (Solver::pass_inputs), so the
/// contact loop sees no more of it than this.
template <int Dim>
struct PassInputs {
    using Vec = typename Space<Dim>::Vec;
    using AngVel = typename Space<Dim>::AngVel;
    Bodies<Dim>& bodies;
    NeighborList<Dim>& lists;
    ForcePass<Dim>& pass;
    const std::vector<Wall<Dim>>& walls;
    const PairFriction* friction;  ///< per material pair
    int n_materials;
    const Vec* v_pred;             ///< per body, the velocity predicted at the force time [m/s]
    const AngVel* w_pred;          ///< [rad/s]
    const Vec* v_step;             ///< per body, the half-step velocity it drifted with [m/s] (friction)
    const AngVel* w_step;          ///< [rad/s]
    bool stretch;                  ///< the springs stretch (false in the set-up pass: no step moved anything)
    const double* speed_bound;     ///< per body, a bound on its surface's speed [m/s] (Solver)
    const double* spin_bound;      ///< its rotation's part [m/s]
    double dt, t;                  ///< the step and the force time [s]
    SumGrid force_grid, torque_grid;  ///< the exact sums' grids: force [N], torque [N m]
    bool sheared;                  ///< Lees-Edwards images (their bounds grow by their speed)
    bool virial;                   ///< sum the pair moments for the stress
    bool record;                   ///< list the contacts that push
    bool sphere_path;              ///< blocks of single spheres on their own path (Solver)
    double speed_limit;            ///< the speed guard of the closing kick [m/s]
    /// Per body, whether its kick waits for other processes' shares of its force (a
    /// distributed run's bodies with ghosts elsewhere: Domain::return_forces); null: none waits.
    const char* kick_later = nullptr;
};

/// One force pass's loop over the contacts, for one normal law, with or without friction, one
/// damping-mass policy, and with or without capsules (segment geometry). Built by every thread
/// of the pass's team from the pass's inputs.
template <int Dim, class Normal, bool Frictional, class DampingMass, bool Capsules>
class ContactSweep {
  public:
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using Pass = ForcePass<Dim>;
    using Slot = typename Pass::Slot;
    using Touch = typename Pass::Touch;
    using Staging = typename Pass::Staging;
    using Kernel = ContactKernel<Dim, Normal, Frictional>;
    using VirialMat = typename Pass::VirialMat;
    static constexpr int n_images = NeighborList<Dim>::n_images;

    /// v_max [m/s]: the fastest body's speed; spin_max [rad/s]: the largest angular speed.
    ContactSweep(const PassInputs<Dim>& in, const std::vector<Normal>& table, double v_max, double spin_max);

    /// Every thread of the team (or one thread alone) runs the blocks, then one of them the
    /// extras and the merge.
    void run();

  private:
    /// A block's running tally: its guard, the kernel's coefficient cache, R* of its last
    /// sphere pair, its pair moments and where its contacts are listed (if they are).
    struct Tally : Pass::Guard {
        typename Kernel::Cache cache;
        double ri = -1.0, rj = -1.0, r_star_ij = 0.0;
        /// Sum of f (x_j - x_i)^T over its pair contacts [N m].
        ExactSum<VirialMat> virial = ExactSum<VirialMat>::zero();
        std::vector<ContactRecord<Dim>>* record = nullptr;
    };

    void own(int k);
    /// Block k; Spheres: its bodies and all their partners are single spheres (see
    /// NeighborList::block_spheres), so no contact has a core and none shares a compound.
    template <bool Spheres>
    void own_block(int k);
    void received(int k);
    void extras();
    template <bool Spheres>
    long candidates(int k, int* cand);
    void apply(int bi, int bj, const Vec& ra, const Vec& rb, const Vec& f, Slot* slot);
    void resolve(const ContactGeometry<Dim>& c, int pair, int bi, int bj, int si, int sj, Vec& xi, Slot* slot,
                 double inv_m, Tally& g);
    /// Staged: the contact may share a compound (else its force is resolved at once).
    template <bool Staged>
    void stage(Staging& st, int bi, int bj, int si, int sj, const Vec& xj_body, const Vec& vj_image,
               const Vec& uj_image, const Vec& c,
               const Vec& n, double delta, double r_star, double r_guard, int pair, std::uint64_t key, Vec& xi,
               Slot* slot, Tally& g);
    void flush(Staging& st, Tally& g);
    /// Groups the staged contacts into compound contacts and finishes their effective masses.
    void group(Staging& st) const;
    template <bool Staged>
    void pair_contact(Staging& st, const PairContact<Dim>& p, const Vec& xa, const Vec& xb, const Vec& sh, Vec& xi,
                      Slot* slot, Tally& g);
    void wall_contact(Staging& st, const Wall<Dim>& w, int sphere, const Vec& x, Vec& xi, Tally& g);
    template <bool Spheres>
    void one_pair_at(Staging& st, PairContact<Dim>& p, Vec* xi2, Tally& g);
    template <bool Spheres>
    void one_wall_at(Staging& st, WallContact<Dim>& wc, Tally& g);

    const PassInputs<Dim>& in_;
    Bodies<Dim>& B;
    NeighborList<Dim>& lists_;
    Pass& pass_;
    const std::vector<Normal>& table_;
    Kernel kernel_;
    const double dt;
    // The grids of the exact sums: force [N], torque and pair moment [N m] (Solver).
    const SumGrid grid_f, grid_t;
    typename Pass::BodySum* const sums;
    // A pair further apart than this cannot touch within the step's window.
    const double reject_margin;
    // Tighter, per pair: a contact's window [delta - dt/2 |delta_dot|, delta + ...] reaches a
    // positive overlap only if the gap g < dt/2 |v_rel| at the contact point, which lies within
    // L/2 + r + g/2 of each centre: g (1 - dt/4 (w_i + w_j)) < dt/2 (bound_i + bound_j), so
    // g < dt/2 (bound_i + bound_j) / (1 - dt/2 spin_max). A pair dropped so is exactly one whose
    // window the law finds empty (the slack covers rounding): the same bits, fewer contacts.
    // A pair that passes but does not overlap is tested again with the relative velocity of
    // the centres, |v_j - v_i| + |w_i| (L_i/2 + r_i) + |w_j| (...), in place of the sum of the
    // bounds (in a flowing bed most near pairs move together).
    double bound_scale;
    const double* speed_bound;
    const double* spin_bound;
    const int nm;
    // Lees-Edwards: an image across the sheared faces moves relative to the box (vshift); the
    // bounds on the relative speeds grow by that speed (zero without shear: the same bits).
    const bool sheared;
    const bool virial;  ///< sum the pair forces' moments for the stress (stress.hpp)
    const bool record;
    const bool kick;
    // A pass on one thread adds each contact's share straight into the second body's sums: the
    // sums are exact, so the order does not matter, and the slots (there only so that two
    // threads never write one body's sums) are neither written nor read.
    const bool direct;
};

#define RODEM_SWEEP template <int Dim, class Normal, bool Frictional, class DampingMass, bool Capsules>
#define RODEM_SWEEP_T ContactSweep<Dim, Normal, Frictional, DampingMass, Capsules>

RODEM_SWEEP
RODEM_SWEEP_T::ContactSweep(const PassInputs<Dim>& in, const std::vector<Normal>& table, double v_max,
                            double spin_max)
    : in_(in),
      B(in.bodies),
      lists_(in.lists),
      pass_(in.pass),
      table_(table),
      kernel_{table.data(), in.friction, in.dt},
      dt(in.dt),
      grid_f(in.force_grid),
      grid_t(in.torque_grid),
      sums(in.pass.sums()),
      reject_margin(2.0 * v_max * in.dt),
      speed_bound(in.speed_bound),
      spin_bound(in.spin_bound),
      nm(in.n_materials),
      sheared(in.sheared),
      virial(in.virial),
      record(in.record),
      kick(in.pass.kick()),
      direct(detail::team_threads() == 1) {
    const double rot = 0.5 * dt * spin_max;
    bound_scale = rot < 0.5 ? 0.5 * dt / (1.0 - rot) * (1.0 + 1e-9) : 1e150;
}

// The contact's force on the second body f (first -> second along n) is added to both bodies:
// the first always (it is in the running block), the second directly when it is in the same
// block, else into the pair's slot. bj = -1: a wall. A fixed body (Bodies::fixed odd) takes
// none; a mobile ghost takes its share for its owner (Domain::return_forces).
RODEM_SWEEP
[[gnu::always_inline]] inline void RODEM_SWEEP_T::apply(int bi, int bj, const Vec& ra, const Vec& rb, const Vec& f,
                                                        Slot* slot) {
    const auto fs = split(grid_f, f);
    if (!B.fixed[bi]) {
        sums[bi].f.subtract(fs);
        sums[bi].tq.subtract(split(grid_t, S::cross(ra, f)));
    }
    if (bj < 0) return;
    Slot* const to = slot ? slot : (B.fixed[bj] & 1) ? nullptr : sums + bj;
    if (to) {
        to->f.add(fs);
        to->tq.add(split(grid_t, S::cross(rb, f)));
    }
}

// The kernel's force of one contact, with the inverse mass [1/kg] its damping is tuned to,
// added to the bodies, the tally, and the optional outputs.
RODEM_SWEEP
[[gnu::always_inline]] inline void RODEM_SWEEP_T::resolve(const ContactGeometry<Dim>& c, int pair, int bi, int bj,
                                                          int si, int sj, Vec& xi, Slot* slot, double inv_m,
                                                          Tally& g) {
    Vec f;
    double fn = 0.0;
    if (!kernel_(pair, c, inv_m, xi, g.cache, f, fn)) return;
    ++g.active;
    apply(bi, bj, c.ra, c.rb, f, slot);
    if (g.record) {
        const Vec f_n = fn * c.n;
        const bool two = bj >= 0;
        g.record->push_back({B.id[bi], two ? B.id[bj] : -1, si - B.first_sphere[bi], two ? sj - B.first_sphere[bj] : sj,
                             c.delta, Vec(B.x[bi] + c.ra), c.n, f_n, Vec(f - f_n)});
    }
    // The branch vector x_j - x_i (j's image) is ra - rb: the contact point cancels.
    // (Once per pair over the processes of a distributed run: each pair is computed on one.)
    if (virial && bj >= 0) g.virial.add(split(grid_t, f * (c.ra - c.rb).transpose()));
}

// Shared by sphere-sphere and sphere-wall: contact point velocities and the contact's own
// inverse mass (by the damping-mass policy); the contact is staged when its window reaches a
// positive overlap (else the law gives no force: its spring is forgotten at once). Without
// compound contacts the force follows at once. xj_body is the second body's centre in the
// image of the contact (unused for a wall); vj_image the image's velocity (a wall: its surface's)
// at the force time, uj_image over the step (the half step).
RODEM_SWEEP
template <bool Staged>
[[gnu::always_inline]] inline void RODEM_SWEEP_T::stage(Staging& st, int bi, int bj, int si, int sj,
                                                        const Vec& xj_body, const Vec& vj_image,
                                                        const Vec& uj_image, const Vec& c,
                                                        const Vec& n, double delta, double r_star, double r_guard,
                                                        int pair, std::uint64_t key, Vec& xi, Slot* slot, Tally& g) {
    const Vec ra = c - B.x[bi];
    // Fixed bodies keep zero predicted velocities and inverse inertia: no branch needed.
    const Vec va = in_.v_pred[bi] + S::cross(in_.w_pred[bi], ra);
    Vec rb = Vec::Zero(), vb = Vec::Zero();
    if (bj >= 0) {
        rb = c - xj_body;
        vb = in_.v_pred[bj] + S::cross(in_.w_pred[bj], rb);
        if (sheared) vb += vj_image;
    } else {
        vb = vj_image;  // a wall's surface velocity at c
    }
    const Vec v_rel = vb - va;
    const double delta_dot = -v_rel.dot(n);
    double inv_m = B.inv_mass[bi] + (bj >= 0 ? B.inv_mass[bj] : 0.0);
    if constexpr (DampingMass::rotational) {
        inv_m += S::rotational_compliance(B.inv_inertia_world[bi], ra, n);
        if (bj >= 0) inv_m += S::rotational_compliance(B.inv_inertia_world[bj], rb, n);
    }
    // (The first test, slightly loose, keeps the division off most contacts.)
    if (delta >= g.ratio * r_guard * (2.0 - 1e-9)) g.take(delta / (2.0 * r_guard), bi);
    ContactGeometry<Dim> geo{c, n, ra, rb, v_rel, delta, delta_dot, r_star, inv_m};
    if constexpr (Frictional) {
        // The spring stretches by what the contact points moved apart over the step.
        if (in_.stretch) {
            const Vec ua = in_.v_step[bi] + S::cross(in_.w_step[bi], ra);
            Vec ub = uj_image;
            if (bj >= 0) {
                ub = in_.v_step[bj] + S::cross(in_.w_step[bj], rb);
                if (sheared) ub += uj_image;
            }
            geo.u_rel = ub - ua;
        }
    }
    if constexpr (!DampingMass::compound || !Staged) {
        (void)st, (void)key;
        resolve(geo, pair, bi, bj, si, sj, xi, slot, inv_m, g);
    } else {
        if (delta + 0.5 * dt * std::abs(delta_dot) <= 0.0) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
        st.touches.push_back({geo, 0.0, bi, bj, pair, 0, si, sj, key, &xi, slot});
    }
}

// Resolves the staged contacts in their order, each with its compound contact's damping mass
// when it shares one (contact/compound.hpp), else with its own.
RODEM_SWEEP
[[gnu::always_inline]] inline void RODEM_SWEEP_T::flush(Staging& st, Tally& g) {
    auto& ts = st.touches;
    auto go = [&](Touch& t, double inv_m) { resolve(t.g, t.pair, t.bi, t.bj, t.si, t.sj, *t.xi, t.slot, inv_m, g); };
    if (ts.size() == 1) {
        go(ts[0], ts[0].g.inv_m);
    } else if (!ts.empty()) {
        group(st);
        for (Touch& t : ts) {
            const auto& cg = st.groups[t.group];
            go(t, cg.inv_mass > 0.0 ? cg.member_inv_mass(t.weight) : t.g.inv_m);
        }
    }
    ts.clear();
}

RODEM_SWEEP
void RODEM_SWEEP_T::group(Staging& st) const {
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
        // A member's share goes with its tangent stiffness, taken at half the window's largest
        // overlap while the centre overlap is still smaller (a contact just starting has
        // delta <= 0 but pushes in the window).
        const double overlap = std::max(t.g.delta, 0.5 * (t.g.delta + 0.5 * dt * std::abs(t.g.delta_dot)));
        t.weight = table_[t.pair].stiffness(overlap, t.g.r_star);
        cg.add(t.weight, overlap, t.g.c, t.g.n);
    }
    for (auto& cg : groups) {
        if (cg.members < 2 || !cg.coherent()) continue;  // (inv_mass 0: each contact alone)
        const Touch& t = ts[cg.first];
        if (t.bj >= 0)
            cg.finish(B.inv_mass[t.bi], B.inv_mass[t.bj], B.inv_inertia_world[t.bi], B.x[t.bi],
                      &B.inv_inertia_world[t.bj], Vec(t.g.c - t.g.rb), Normal::exponent);
        else
            cg.finish(B.inv_mass[t.bi], 0.0, B.inv_inertia_world[t.bi], B.x[t.bi], nullptr, Vec::Zero(),
                      Normal::exponent);
    }
}

// One sphere-sphere (or capsule) contact between points xa (on sphere i) and xb (on j's image
// nearest i).
RODEM_SWEEP
template <bool Staged>
[[gnu::always_inline]] inline void RODEM_SWEEP_T::pair_contact(Staging& st, const PairContact<Dim>& p, const Vec& xa,
                                                               const Vec& xb, const Vec& sh, Vec& xi, Slot* slot,
                                                               Tally& g) {
    const Vec d = xb - xa;
    const double ri = B.sphere_r[p.i], rj = B.sphere_r[p.j];
    const double rs = ri + rj;
    const double reach = rs + reject_margin + dt * lists_.vshift_norm[p.image];
    const double dist2 = d.squaredNorm();
    if (dist2 >= reach * reach) {
        // Not touching: the spring is forgotten (written only when it holds something, so idle
        // pairs do not dirty their cache lines).
        if constexpr (Frictional)
            if (xi.squaredNorm() != 0.0) xi = Vec::Zero();
        return;
    }
    const double dist = std::sqrt(dist2);
    if (dist > rs) {
        const double rel = (in_.v_pred[p.bj] + lists_.vshift[p.image] - in_.v_pred[p.bi]).norm() + spin_bound[p.bi] +
                           spin_bound[p.bj];
        if (dist - rs >= rs * 1e-12 + bound_scale * rel) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
    }
    const Vec n = d * (1.0 / dist);
    const double delta = rs - dist;
    const Vec c = xa + (ri - 0.5 * delta) * n;
    if (ri != g.ri || rj != g.rj) g.ri = ri, g.rj = rj, g.r_star_ij = ri * rj / rs;
    stage<Staged>(st, p.bi, p.bj, p.i, p.j, Vec(B.x[p.bj] + sh), lists_.vshift[p.image], lists_.vshift[p.image], c, n,
                  delta, g.r_star_ij,
                  std::min(ri, rj), B.material[p.bi] * nm + B.material[p.bj],
                  detail::pair_key(p.bi, p.bj, p.image, n_images), xi, slot, g);
}

RODEM_SWEEP
[[gnu::always_inline]] inline void RODEM_SWEEP_T::wall_contact(Staging& st, const Wall<Dim>& w, int sphere,
                                                               const Vec& x, Vec& xi, Tally& g) {
    Vec n;
    const double r = B.sphere_r[sphere];
    const double delta = w.overlap(x, r, n);
    const int b = B.sphere_body[sphere];
    // The relative speed is bounded by the body's own bound and the wall's (zero standing still).
    if (delta <= -(reject_margin + 2.0 * dt * w.speed_max) ||
        -delta >= r * 1e-12 + bound_scale * (speed_bound[b] + w.speed_max) ||
        (w.has_seam && w.defers(x, in_.walls, in_.t))) {
        if constexpr (Frictional) xi = Vec::Zero();
        return;
    }
    const Vec c = x - (r - 0.5 * delta) * n;
    // The sphere's body is the first body and the wall (-1) the second, so the normal passed
    // points from the sphere into the wall.
    // (The surface's velocity over the step, for the spring: at the half step.)
    const Vec u_wall = Frictional ? w.surface_velocity(c, in_.t - 0.5 * dt) : Vec::Zero();
    stage<true>(st, b, -1, sphere, static_cast<int>(&w - in_.walls.data()), Vec::Zero(), w.surface_velocity(c, in_.t),
                u_wall, c, Vec(-n), delta, r, r, B.material[b] * nm + w.material, detail::wall_key(b, w.floor_id()), xi,
                nullptr, g);
}

// A listed pair: one contact of two spheres, or one or two of capsules (the ends of the common
// stretch of parallel cores, each with its own spring).
RODEM_SWEEP
template <bool Spheres>
[[gnu::always_inline]] inline void RODEM_SWEEP_T::one_pair_at(Staging& st, PairContact<Dim>& p, Vec* xi2, Tally& g) {
    Slot* const slot = p.slot >= 0 && !direct ? pass_.slots() + p.slot : nullptr;  // (zero at the start of the pass)
    const Vec& sh = lists_.shift[p.image];
    if constexpr (Capsules && !Spheres) {
        const double ha = B.sphere_half_length[p.i], hb = B.sphere_half_length[p.j];
        if (ha > 0.0 || hb > 0.0) {
            const Vec ua = (2.0 * ha) * B.a[p.bi], ub = (2.0 * hb) * B.a[p.bj];
            const Vec xj = B.sphere_x[p.j] + sh;
            Vec ca[2], cb[2];
            const int mc = geometry::segment_contacts(Vec(B.sphere_x[p.i] - 0.5 * ua), ua, Vec(xj - 0.5 * ub), ub, ca, cb);
            pair_contact<true>(st, p, ca[0], cb[0], sh, p.xi, slot, g);
            if (mc == 2)
                pair_contact<true>(st, p, ca[1], cb[1], sh, *xi2, slot, g);
            else if constexpr (Frictional)
                *xi2 = Vec::Zero();
            return;
        }
    }
    // (Two single spheres touch once: their compound is that contact alone.)
    pair_contact<!Spheres>(st, p, B.sphere_x[p.i], Vec(B.sphere_x[p.j] + sh), sh, p.xi, slot, g);
}

RODEM_SWEEP
template <bool Spheres>
[[gnu::always_inline]] inline void RODEM_SWEEP_T::one_wall_at(Staging& st, WallContact<Dim>& wc, Tally& g) {
    const Wall<Dim>& w = in_.walls[wc.wall];
    if (!w.active(in_.t)) return;
    if constexpr (Capsules && !Spheres) {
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
}

// Most listed pairs do not touch: a tight first sweep (no unpredictable branch) keeps the
// candidates of block k, in pair order, and the contact sweep visits only those. Returns how
// many.
RODEM_SWEEP
template <bool Spheres>
[[gnu::always_inline]] inline long RODEM_SWEEP_T::candidates(int k, int* cand) {
    constexpr bool cored = Capsules && !Spheres;
    auto& pairs = lists_.pairs;
    const auto& shift = lists_.shift;
    const auto& vshift_norm = lists_.vshift_norm;
    Vec* const pair_xi2 = lists_.pair_xi2.data();  // (sized when Capsules, see ForcePass::begin)
    const auto& bp = lists_.block_pair_first;
    long nc = 0;
    for (long m = bp[k]; m < bp[k + 1]; ++m) {
        auto& p = pairs[m];
        const Vec d = B.sphere_x[p.j] + shift[p.image] - B.sphere_x[p.i];
        const double rs = B.sphere_r[p.i] + B.sphere_r[p.j];
        const double vs = vshift_norm[p.image];
        double reach = std::min(rs + reject_margin + dt * vs,
                                rs * (1.0 + 1e-12) + bound_scale * (speed_bound[p.bi] + speed_bound[p.bj] + vs));
        double cores = 0.0;
        if constexpr (cored) {
            cores = B.sphere_half_length[p.i] + B.sphere_half_length[p.j];
            reach += cores;
        } else {
            // The contact's own test (pair_contact) with the centres' relative speed, loosened
            // so that it keeps every pair that test keeps: the 1-norm bounds the speed from
            // above (no root here), and the slack covers the rounding of squares against roots.
            // In a flow most neighbours move together: about half the candidates drop out here.
            const Vec dv = in_.v_pred[p.bj] - in_.v_pred[p.bi];
            const double rel = dv.cwiseAbs().sum() + vs + spin_bound[p.bi] + spin_bound[p.bj];
            reach = std::min(reach, (rs * (1.0 + 1e-12) + bound_scale * rel) * (1.0 + 1e-9));
        }
        const bool near = d.squaredNorm() < reach * reach;
        cand[nc] = static_cast<int>(m);
        nc += near;
        // A spring left by a contact that ended is forgotten. One branch, rarely taken (most
        // pairs are neither near nor hold a spring): branching on `near` itself was
        // mispredicted for about every tenth pair.
        if constexpr (Frictional) {
            if (static_cast<int>(!near) & static_cast<int>(p.xi.squaredNorm() != 0.0)) p.xi = Vec::Zero();
            if constexpr (cored)
                if (!near && cores > 0.0 && pair_xi2[m].squaredNorm() != 0.0) pair_xi2[m] = Vec::Zero();
        }
    }
    return nc;
}

// Block k: its candidates, then its pair contacts and wall contacts, each first body's run
// staged whole (the pairs of one first body are consecutive, the lists being in sphere order,
// and so are the wall contacts of one body), then resolved.
RODEM_SWEEP
void RODEM_SWEEP_T::own(int k) {
    if (in_.sphere_path && lists_.block_spheres[k])
        own_block<true>(k);
    else
        own_block<false>(k);
}

RODEM_SWEEP
template <bool Spheres>
void RODEM_SWEEP_T::own_block(int k) {
    // A local tally, stored once (see ForcePass::store_block).
    Tally g;
    if (record) g.record = pass_.block_records(k);
    Staging& st = pass_.staging();
    auto& pairs = lists_.pairs;
    auto& walls = lists_.wall_contacts;
    int* cand = pass_.candidates() + lists_.block_pair_first[k];
#ifdef RODEM_PASS_CYCLES
    const auto c0 = __builtin_ia32_rdtsc();
#endif
    const long nc = candidates<Spheres>(k, cand);
#ifdef RODEM_PASS_CYCLES
    const auto c1 = __builtin_ia32_rdtsc();
#endif
    if constexpr (Spheres) {
        for (long c = 0; c < nc; ++c) one_pair_at<true>(st, pairs[cand[c]], nullptr, g);
    } else {
        Vec* const pair_xi2 = lists_.pair_xi2.data();
        int run = -1;
        for (long c = 0; c < nc; ++c) {
            const long m = cand[c];
            if (pairs[m].bi != run) flush(st, g), run = pairs[m].bi;
            one_pair_at<false>(st, pairs[m], Capsules ? pair_xi2 + m : nullptr, g);
        }
        flush(st, g);
    }
#ifdef RODEM_PASS_CYCLES
    const auto c2 = __builtin_ia32_rdtsc();
#endif
    int run = -1;
    const auto& bw = lists_.block_wall_first;
    for (long m = bw[k]; m < bw[k + 1]; ++m) {
        const int b = B.sphere_body[walls[m].sphere];
        if (b != run) flush(st, g), run = b;
        one_wall_at<Spheres>(st, walls[m], g);
    }
    flush(st, g);
#ifdef RODEM_PASS_CYCLES
    const auto& bp = lists_.block_pair_first;
    detail::pass_cycles.add(c1 - c0, c2 - c1, __builtin_ia32_rdtsc() - c2, bp[k + 1] - bp[k], nc);
#endif
    pass_.store_block(k, g, g.virial, virial);
}

// Block k's slots, then (with the kick) its bodies' closing half kicks: they now have all their
// forces. Each slot is zeroed once read, by the thread that reads it: ready for the next pass
// (zeroed by another thread, e.g. before the pass, its cache line would cross between the
// cores once more per step; zeroed in the candidate sweep, a branch per pair).
RODEM_SWEEP
void RODEM_SWEEP_T::received(int k) {
    const auto& bs = lists_.block_slot_first;
    const auto& slot_body = lists_.slot_body;
    Slot* const slots = pass_.slots();
    for (int e = direct ? bs[k + 1] : bs[k]; e < bs[k + 1]; ++e) {
        const int b = slot_body[e];
        if (!(B.fixed[b] & 1)) {
            sums[b].f.add(slots[e].f);
            sums[b].tq.add(slots[e].tq);
        }
        slots[e] = Slot::zero();
    }
    if (kick) {
        const auto& bbf = lists_.block_body_first;
        double bad = 0.0;
        const char* later = in_.kick_later;
        for (int b = bbf[k]; b < bbf[k + 1]; ++b)
            if (!B.fixed[b] && !(later && later[b])) {
                pass_.finish(B, b);
                bad = std::max(bad, detail::closing_kick(B, b, 0.5 * dt, in_.speed_limit));
            }
        pass_.store_bad(k, bad);
    }
}

// Contacts of bodies added since the last build, after the blocks, on one thread. They come in
// no body order: each list is staged whole (the compound keys name both bodies). Then the merge.
RODEM_SWEEP
void RODEM_SWEEP_T::extras() {
    Tally extra;
    if (record) extra.record = pass_.extra_records();
    Staging& st = pass_.staging();
    for (std::size_t e = 0; e < lists_.extra_pairs.size(); ++e)
        one_pair_at<false>(st, lists_.extra_pairs[e], &lists_.extra_xi2[e], extra);
    flush(st, extra);
    for (auto& wc : lists_.extra_walls) one_wall_at<false>(st, wc, extra);
    flush(st, extra);
    pass_.count_blocks(lists_.n_blocks(), in_.sphere_path ? lists_.n_sphere_blocks() : 0);
    pass_.merge(extra, extra.virial, virial, record);
}

// Run by every thread of a team (the worksharing loops share the blocks out) or by one thread
// alone (they run whole): each block's sums are the same whichever thread runs it.
RODEM_SWEEP
void RODEM_SWEEP_T::run() {
    pass_.run_blocks(lists_.n_blocks(), [this](int k) { own(k); }, [this](int k) { received(k); });
#pragma omp single nowait
    extras();  // (the end of the team's region is the barrier after it)
}

#undef RODEM_SWEEP
#undef RODEM_SWEEP_T

}  // namespace rodem
