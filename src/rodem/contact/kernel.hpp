// SPDX-License-Identifier: MIT
// The contact kernel: what one contact's force is, from its geometry (LAMMPS GRANULAR's split:
// the force pass finds the geometry, the kernel hands it to the sub-models). The normal law is a
// template parameter (LinearDashpot, Hertz, ...), the tangential law is Cundall-Strack when the
// scene has friction; both are chosen once per force pass, and the kernel holds no state of
// its own beyond a cache of the law's coefficients.
#pragma once
#include <cmath>

#include "rodem/contact/tangential.hpp"
#include "rodem/contact/window.hpp"
#include "rodem/space.hpp"

namespace rodem {

struct MaterialSpec;

/// Tangential parameters of a material pair.
struct PairFriction {
    double mu = 0.0;
    double kt_ratio = 2.0 / 7.0;  ///< k_t / (tangent) k_n
    double gt_ratio = 0.0;        ///< gamma_t / gamma_n
    /// The pair of materials a and b: geometric mean of the friction coefficients, mean ratios.
    static PairFriction mix(const MaterialSpec& a, const MaterialSpec& b);
};

/// One contact as the force pass finds it: point c, unit normal n (from the first body into the
/// second), the lever arms from the two centres (rb zero for a wall), the second body's velocity
/// relative to the first's at c [m/s], the overlap [m] and its rate [m/s] (> 0 approaching), R*
/// [m], the contact's own inverse mass along n [1/kg] (by the damping-mass policy), and, with
/// friction, the relative velocity at c over the step (the half-step velocities) [m/s].
template <int Dim>
struct ContactGeometry {
    using Vec = typename Space<Dim>::Vec;
    Vec c, n, ra, rb, v_rel;
    double delta, delta_dot, r_star, inv_m;
    Vec u_rel = Vec::Zero();
};

/// The force of one contact of material pair `pair`, with its damping tuned to the inverse mass
/// inv_m [1/kg] (the contact's own, or its share of a compound contact).
template <int Dim, class Normal, bool Frictional>
struct ContactKernel {
    using Vec = typename Space<Dim>::Vec;
    const Normal* laws;           ///< per material pair
    const PairFriction* friction;  ///< per material pair
    double dt;                    ///< [s]

    /// The law's coefficients of the last contact: consecutive contacts mostly share the damping
    /// mass and R* (equal rods, or a rod and a wall), and then the division and square roots
    /// they cost are not redone (same values, same bits).
    struct Cache {
        int pair = -1;
        double inv_m = 0.0, r_star = 0.0;
        typename Normal::Coeffs cf{};
    };

    /// Sets f to the contact's force on the second body [N] and fn to its normal part's
    /// magnitude, and updates the tangential spring xi [m]. Returns false when the law finds no
    /// force in the step's window (the spring is then forgotten, f and fn are not set).
    [[gnu::always_inline]] bool operator()(int pair, const ContactGeometry<Dim>& g, double inv_m, Vec& xi,
                                           Cache& cache, Vec& f, double& fn) const {
        const Normal& law = laws[pair];
        if (pair != cache.pair || inv_m != cache.inv_m || g.r_star != cache.r_star)
            cache.pair = pair, cache.inv_m = inv_m, cache.r_star = g.r_star,
            cache.cf = law.coeffs(1.0 / inv_m, g.r_star);
        const NormalResult nr = law.force(g.delta, g.delta_dot, dt, cache.cf);
        if (nr.active == 0.0) {
            if constexpr (Frictional) xi = Vec::Zero();
            return false;
        }
        fn = nr.force;
        f = nr.force * g.n;
        if constexpr (Frictional) {
            const PairFriction& fr = friction[pair];
            if (fr.mu > 0.0) {
                const Vec v_t = g.v_rel - g.v_rel.dot(g.n) * g.n;
                const Vec u_t = g.u_rel - g.u_rel.dot(g.n) * g.n;
                // The law's own stiffness and damping at this overlap (no second evaluation).
                const double k_t = fr.kt_ratio * nr.stiffness;
                const double gamma_t = fr.gt_ratio > 0.0 ? fr.gt_ratio * nr.damping * nr.damping_scale : 0.0;
                f += CundallStrack::force(xi, g.n, u_t, v_t, k_t, gamma_t, fr.mu, nr.force, dt, nr.active);
            }
        }
        return true;
    }
};

}  // namespace rodem
