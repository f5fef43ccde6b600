// SPDX-License-Identifier: MIT
// Compound contact: the normal damping shared by every sphere contact that is active between the
// same two bodies (or a body and one floor of coplanar walls) in a force pass.
//
// Tuned alone, each of n parallel sphere contacts gets gamma_i = 2 zeta sqrt(k_i m_i). Together
// they act on the pair as one spring K = sum k_i and one dashpot sum gamma_i, so a rod landing flat
// (n equal contacts, m_i = M) has the damping ratio sum gamma_i / (2 sqrt(K M)) = sqrt(n) zeta and
// rebounds far below e. The compound rule instead gives the pair one dashpot
//   Gamma = 2 zeta sqrt(w(p) K M_c),   w(p) = (p + 1) / (2 p),
// with M_c the pair's effective mass at the compound force centre c = sum k_i c_i / K along the
// resultant normal N = sum k_i n_i / |sum k_i n_i|, and p = delta_c K / F the local exponent of the
// pair's force-overlap curve (delta_c the deepest member's overlap, F = sum F_i), and splits it in
// proportion to stiffness, gamma_i = Gamma k_i / K. A power-law contact (delta^p) damped this way
// rebounds with e exactly (its phase plane is the linear oscillator's), and each law's own dashpot is
// 2 zeta sqrt(w(p0) k m) at its exponent p0 (1 linear, 3/2 Hertz), so this is the single-contact
// law with the damping mass
//   m_i = M_c (k_i / K) w(p) / w(p0).
// Equal members in phase have p = p0 (n k on the mass M_c: one contact of the law); members that
// joined late at smaller overlaps make the curve steeper (p > p0), which a w(p0) dashpot over-damps.
// One contact (n = 1) is the law as before, bit for bit. The tangential dashpot is a ratio of the
// normal one, so it follows the same rule. docs/model.md derives it in full.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "rodem/rod_shape.hpp"
#include "rodem/space.hpp"

namespace rodem {

/// Sums of one compound contact: stiffness weight K = sum k_i [N/m], sum k_i delta_i [N], the
/// deepest member's overlap [m], sum k_i c_i, sum k_i n_i.
template <int Dim>
struct Compound {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    std::uint64_t key = 0;  ///< (first body, second body and image) or (body, floor)
    int members = 0;
    int first = 0;  ///< index of its first contact where they are staged
    double K = 0.0;
    double kd = 0.0, delta_max = 0.0;
    Vec kc = Vec::Zero(), kn = Vec::Zero();
    /// Inverse effective mass at the force centre along the resultant normal [1/kg]; 0 until
    /// finished (then members > 1 only).
    double inv_mass = 0.0;

    /// Adds a member's stiffness weight k [N/m] at its overlap delta [m] > 0, point c and normal n
    /// (members is counted apart).
    void add(double k, double delta, const Vec& c, const Vec& n) {
        K += k;
        kd += k * delta;
        delta_max = std::max(delta_max, delta);
        kc += k * c;
        kn += k * n;
    }
    /// Normals that cancel (a rod pinched at both ends by one body) have no common direction:
    /// such a group is left to its contacts, each alone.
    bool coherent() const { return kn.norm() > 0.5 * K; }
    /// inv_mass of a pair of bodies with inverse masses [1/kg] and world inverse inertias, centres
    /// xi and xj (xj: the image the contacts saw; ignored when inv_inertia_j is null, a wall),
    /// for a law of exponent p0 (F_i = k_i delta_i / p0).
    void finish(double inv_mass_i, double inv_mass_j, const typename S::InvInertiaWorld& inv_inertia_i,
                const Vec& xi, const typename S::InvInertiaWorld* inv_inertia_j, const Vec& xj, double p0) {
        const Vec c = kc / K;
        const Vec n = kn.normalized();
        inv_mass = inv_mass_i + inv_mass_j + S::rotational_compliance(inv_inertia_i, Vec(c - xi), n);
        if (inv_inertia_j) inv_mass += S::rotational_compliance(*inv_inertia_j, Vec(c - xj), n);
        inv_mass *= steepness_factor(p0, delta_max * K / kd);
    }
    /// w(p0) / w(p) for the local exponent p = p0 r, r = delta_c K / sum k_i delta_i >= 1:
    /// (p0 + 1) r / (p0 r + 1), 1 for r = 1 and at most (p0 + 1) / p0.
    static double steepness_factor(double p0, double r) { return (p0 + 1.0) * r / (p0 * r + 1.0); }
    /// The inverse damping mass of a member of stiffness k: 1 / (M_c k / K).
    double member_inv_mass(double k) const { return inv_mass * (K / k); }
};

}  // namespace rodem

namespace rodem {

/// The stiffest compound contacts two bodies can form, for the time step: their normal stiffness
/// in units of one sphere contact's at the reference overlap delta_ref [m]. `ratio(delta)` is the
/// law's tangent stiffness at overlap delta over its value at delta_ref (1 for a linear law).
///
/// Lying flat on a wall, every sphere of a rod touches at once (a capsule: both ends of its core).
inline double flat_on_wall_contacts(const RodShape& a) { return a.is_capsule() ? 2.0 : a.N; }

/// Two rods side by side, parallel, pressed to the overlap delta_ref at their closest sphere
/// pair: the lateral stiffness d F / d h of all sphere pairs then overlapping, summed over the
/// axial phases 0, s/4 and s/2 of one rod against the other (aligned and staggered) and the
/// largest kept. A pair at axial offset u and lateral distance h (centre distance rho) pushes
/// F = k (D - rho) along (h, u) / rho, whose lateral part has d F_h / d h = k (h^2 / rho^2 -
/// (D - rho) u^2 / rho^3). A capsule against a capsule touches at the two ends of the common core
/// stretch; a capsule against a rod, with each of the rod's spheres along its core.
template <class Ratio>
double parallel_contacts(const RodShape& a, const RodShape& b, double delta_ref, Ratio&& ratio) {
    if (a.is_capsule() && b.is_capsule()) return 2.0;
    if (a.is_capsule() || b.is_capsule()) {
        const RodShape& cap = a.is_capsule() ? a : b;
        const RodShape& rod = a.is_capsule() ? b : a;
        int n = 0;
        for (int k = 0; k < rod.N; ++k) n += std::abs(rod.offset(k)) <= 0.5 * cap.L_core;
        return std::max(n, 1);
    }
    const double D = a.r() + b.r();
    double best = 1.0;
    for (double phase : {0.0, 0.25, 0.5}) {
        const double shift = phase * b.s;
        double u_min = 1e300;
        for (int p = 0; p < a.N; ++p)
            for (int q = 0; q < b.N; ++q) u_min = std::min(u_min, std::abs(a.offset(p) - b.offset(q) - shift));
        const double reach = D - delta_ref;
        if (u_min >= reach) continue;
        const double h = std::sqrt(reach * reach - u_min * u_min);
        double k = 0.0;
        for (int p = 0; p < a.N; ++p)
            for (int q = 0; q < b.N; ++q) {
                const double u = a.offset(p) - b.offset(q) - shift;
                const double rho = std::sqrt(h * h + u * u);
                if (rho >= D) continue;
                k += (h * h / (rho * rho) - (D - rho) * u * u / (rho * rho * rho)) * ratio(D - rho);
            }
        best = std::max(best, k);
    }
    return best;
}

}  // namespace rodem
