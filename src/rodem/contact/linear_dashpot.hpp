// SPDX-License-Identifier: MIT
// LinearDashpot: normal law F_n = max(0, k_n delta + gamma_n delta_dot) (docs/model.md: the paper's model).
//
// The force is clipped at zero: the contact never pulls, and it ends when the force (not the
// overlap) reaches zero. The restitution of the clipped oscillator m x'' + gamma x' + k x = 0
// (Schwager & Poeschel 2007), with eta = gamma / (2m), omega = sqrt(k/m - eta^2):
//   e   = exp(-(eta/omega) (pi - atan2(2 eta omega, omega^2 - eta^2)))
//   t_c = (pi - atan2(2 eta omega, omega^2 - eta^2)) / omega
// and, overdamped (zeta > 1, needed for e < exp(-2)), e = r^((1+r)/(1-r)) with r = l1/l2 the ratio
// of the two decay rates. It depends on the damping ratio zeta = eta / sqrt(k/m) only, so zeta is
// derived once from e and
// gamma_n = 2 zeta sqrt(k_n m_eff) follows the mass the contact feels.
#pragma once
#include <cmath>

#include "rodem/contact/law_params.hpp"
#include "rodem/contact/window.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem {

struct LinearDashpot {
    static constexpr const char* keyword = "linear";  ///< what material.contact selects
    /// The material keys it reads (and a restart fixes).
    static constexpr LawParam params[] = {
        {"stiffness", &MaterialSpec::stiffness, "N/m", 0.0, LawParam::unbounded, LawParam::required,
         "k_n of the linear spring"},
    };
    /// k_t / k_n without the material's own: the tangential and normal periods of a sphere match.
    static double default_tangential_ratio(const MaterialSpec&) { return 2.0 / 7.0; }
    static constexpr const char* default_tangential_ratio_text = "2/7";
    /// Largest dt / t_c accepted: below the smallest blow-up point of the stability map
    /// (verification/stability: repeated elastic impacts stay bounded up to dt = 0.3 t_c).
    static constexpr double stable_fraction = 0.25;
    double k_n = 0.0;   ///< normal stiffness [N/m]
    double zeta = 0.0;  ///< damping ratio, derived from the restitution e in (0, 1]

    static LinearDashpot from_restitution(double k_n, double e) { return {k_n, zeta_for_restitution(e)}; }
    /// The law between materials a and b: springs in series, the geometric mean of e.
    static LinearDashpot mix(const MaterialSpec& a, const MaterialSpec& b);
    static double restitution_for_zeta(double zeta);
    static double zeta_for_restitution(double e);

    double damping_for_restitution(double m_eff) const { return 2.0 * zeta * std::sqrt(k_n * m_eff); }
    /// Duration of an isolated contact with effective mass m_eff [s]; independent of speed.
    double contact_time(double m_eff, double /*v*/ = 0.0, double /*r_star*/ = 0.0) const;
    /// Tangent stiffness [N/m] (for the tangential spring and the stability limit).
    double stiffness(double /*delta*/, double /*r_star*/) const { return k_n; }
    /// Exponent of the elastic force in the overlap (F = k delta / exponent, k the tangent stiffness).
    static constexpr double exponent = 1.0;

    /// What a contact's force needs of its effective mass [kg] and radius [m]: the damping
    /// [N s/m] (the force pass keeps it while consecutive contacts share m_eff).
    struct Coeffs {
        double gamma;
    };
    Coeffs coeffs(double m_eff, double /*r_star*/) const { return {damping_for_restitution(m_eff)}; }
    /// Window-averaged force over [t - dt/2, t + dt/2] (see window.hpp). delta [m] > 0 overlap,
    /// delta_dot [m/s] > 0 approaching.
    [[gnu::always_inline]] NormalResult force(double delta, double delta_dot, double dt, double m_eff,
                                              double r_star) const {
        return force(delta, delta_dot, dt, coeffs(m_eff, r_star));
    }
    [[gnu::always_inline]] NormalResult force(double delta, double delta_dot, double dt, const Coeffs& cf) const {
        const double gamma = cf.gamma;
        const double threshold = delta_dot < 0.0 ? -gamma * delta_dot / k_n : 0.0;
        const Window w = Window::make(delta, delta_dot, dt, threshold);
        switch (w.kind) {
            case Window::full: return {k_n * delta + gamma * delta_dot, 1.0, k_n, gamma, 1.0};
            case Window::partial: {
                const double integral = 0.5 * k_n * (w.hi * w.hi - w.a * w.a) + gamma * delta_dot * (w.hi - w.a);
                return {integral / (w.hi - w.lo), w.active_fraction(), k_n, gamma, 1.0};
            }
            default: return {};
        }
    }
};

}  // namespace rodem
