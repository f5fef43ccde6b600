// SPDX-License-Identifier: MIT
// Hertz: normal law F_n = max(0, k_h delta^(3/2) + c sqrt(m_eff k_h) delta^(1/4) delta_dot) with
// k_h = 4/3 E* sqrt(R*) (docs/model.md, contact laws).
//
// Clipped at zero like LinearDashpot. With this damping (Tsuji et al. 1992 form) the restitution
// does not depend on the impact speed: in units delta0 = (m v^2 / k_h)^(2/5), t0 = delta0 / v the
// contact obeys x'' = -max(0, x^(3/2) + c x^(1/4) x'), so e depends on c alone. c is found from e
// by solving that equation numerically once per restitution value (no fitted formula), so a
// single sphere on a wall rebounds with e to the solver's precision.
#pragma once
#include <algorithm>
#include <cmath>

#include "rodem/contact/law_params.hpp"
#include "rodem/contact/window.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem {

struct Hertz {
    static constexpr const char* keyword = "hertz";  ///< what material.contact selects
    /// The material keys it reads (and a restart fixes).
    static constexpr LawParam params[] = {
        {"youngs_modulus", &MaterialSpec::youngs_modulus, "Pa", 0.0, LawParam::unbounded, LawParam::required,
         "Young's modulus E"},
        {"poisson_ratio", &MaterialSpec::poisson_ratio, "", -1.0, 0.5, 0.3, "Poisson's ratio nu"},
    };
    /// k_t / k_n without the material's own: Mindlin's ratio for the tangent normal stiffness.
    static double default_tangential_ratio(const MaterialSpec& m) {
        return 2.0 * (1 - m.poisson_ratio) / (2 - m.poisson_ratio);
    }
    static constexpr const char* default_tangential_ratio_text = "2(1-nu)/(2-nu)";
    /// Largest dt / t_c accepted (verification/stability: repeated elastic impacts stay bounded
    /// up to dt = 0.1 t_c; the stiffness grows as sqrt(delta), so Hertz tolerates less).
    static constexpr double stable_fraction = 0.08;
    double E_star = 0.0;  ///< effective Young's modulus [Pa]
    double c = 0.0;       ///< dimensionless damping, derived from e

    static Hertz from_restitution(double E_star, double e) { return {E_star, c_for_restitution(e)}; }
    /// The law between materials a and b: E* = 1 / ((1 - nu_a^2) / E_a + (1 - nu_b^2) / E_b), the
    /// geometric mean of e.
    static Hertz mix(const MaterialSpec& a, const MaterialSpec& b);
    /// Restitution and dimensionless contact time of the scaled equation for a given c.
    static void scaled_impact(double c, double& e, double& tau_c);
    static double c_for_restitution(double e);

    double k_h(double r_star) const { return 4.0 / 3.0 * E_star * std::sqrt(r_star); }
    double damping_for_restitution(double m_eff, double r_star) const {
        return c * std::sqrt(m_eff * k_h(r_star));
    }
    /// Contact time [s] of an impact at speed v [m/s] with effective mass m_eff and radius r_star.
    double contact_time(double m_eff, double v, double r_star) const;
    double stiffness(double delta, double r_star) const {
        return 1.5 * k_h(r_star) * std::sqrt(std::max(delta, 0.0));
    }
    /// Exponent of the elastic force in the overlap (F = k delta / exponent, k the tangent stiffness).
    static constexpr double exponent = 1.5;

    /// What a contact's force needs of its effective mass [kg] and radius [m]: k_h [N/m^1.5] and
    /// the damping constant c sqrt(m_eff k_h) (the force pass keeps them while consecutive
    /// contacts share m_eff and R*).
    struct Coeffs {
        double k, g;
    };
    Coeffs coeffs(double m_eff, double r_star) const {
        const double k = k_h(r_star);
        return {k, c * std::sqrt(m_eff * k)};
    }
    [[gnu::always_inline]] NormalResult force(double delta, double delta_dot, double dt, double m_eff, double r_star) const {
        return force(delta, delta_dot, dt, coeffs(m_eff, r_star));
    }
    [[gnu::always_inline]] NormalResult force(double delta, double delta_dot, double dt, const Coeffs& cf) const {
        const double k = cf.k, g = cf.g;
        // The clipping threshold t (k t^1.5 + g t^0.25 delta_dot = 0 when separating) is
        // t = (-g delta_dot / k)^0.8; the window is decided on t^1.25 = -g delta_dot / k, so the
        // power is taken only for a partial window. Approaching (t = 0) the signs decide alone.
        const double half = 0.5 * dt * delta_dot;
        const double lo = std::min(delta - half, delta + half), hi = std::max(delta - half, delta + half);
        const bool separating = delta_dot < 0.0;
        const double t125 = separating ? -g * delta_dot / k : 0.0;
        auto p125 = [](double x) { return x * std::sqrt(std::sqrt(x)); };
        if (hi <= 0.0 || (separating && p125(hi) <= t125)) return {};
        if (lo >= 0.0 && (!separating || p125(lo) >= t125)) {
            const double sd = std::sqrt(delta), qd = std::sqrt(sd);
            return {k * delta * sd + g * qd * delta_dot, 1.0, 1.5 * k * sd, g, qd};
        }
        // Partial: the force pushes over [a, hi] of the window, a the threshold itself.
        const double a = std::clamp(separating ? std::pow(t125, 0.8) : 0.0, lo, hi);
        auto p52 = [](double x) { return x * x * std::sqrt(x); };
        const double integral = 0.4 * k * (p52(hi) - p52(a)) + 0.8 * g * delta_dot * (p125(hi) - p125(a));
        const double sd = std::sqrt(std::max(delta, 0.0));
        return {integral / (hi - lo), (hi - a) / (hi - lo), 1.5 * k * sd, g, std::sqrt(sd)};
    }
};

}  // namespace rodem
