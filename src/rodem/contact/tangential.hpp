// SPDX-License-Identifier: MIT
// Tangential law (docs/model.md): CundallStrack, a spring on the accumulated tangential
// displacement with a Coulomb cap |F_t| <= mu F_n and optional tangential damping. Scenes
// without friction skip it altogether (the force pass is compiled without it).
#pragma once
#include <cmath>

namespace rodem {

struct CundallStrack {
    /// Update the spring xi [m] of one contact and return the tangential force [N] on the second
    /// body. n: unit normal (first -> second); u_t: tangential relative velocity of the second body
    /// at the contact over the step (the half-step velocities the bodies drifted with) [m/s], which
    /// stretches the spring; v_t: the same at the force time [m/s], which the dashpot sees;
    /// k_t [N/m], gamma_t [N s/m]; f_n: window-averaged normal force [N]; active: fraction of the
    /// step the contact existed (the spring only stretches while touching).
    template <class Vec>
    [[gnu::always_inline]] static Vec force(Vec& xi, const Vec& n, const Vec& u_t, const Vec& v_t, double k_t,
                                            double gamma_t, double mu, double f_n, double dt, double active) {
        // Keep the spring in the current tangent plane, with its length (the frame rotates).
        const double len = xi.norm();
        xi -= xi.dot(n) * n;
        const double len_new = xi.norm();
        if (len_new > 0.0) xi *= len / len_new;
        // The stretch over the step is what the contact points moved apart: the midpoint rule on
        // the half-step velocities (second order; the force time's velocity would be first).
        xi += u_t * (dt * active);
        Vec f = -k_t * xi - (gamma_t * active) * v_t;
        const double f_max = mu * f_n;
        const double f_norm = f.norm();
        if (f_norm > f_max) {
            // Gross sliding: the force sits on the Coulomb limit and the spring holds exactly the
            // stretch that the limit allows, so sticking resumes without a jump.
            f *= (f_norm > 0.0 ? f_max / f_norm : 0.0);
            xi = (k_t > 0.0) ? Vec(-(f + (gamma_t * active) * v_t) / k_t) : Vec(Vec::Zero());
        }
        return f;
    }
};

}  // namespace rodem
