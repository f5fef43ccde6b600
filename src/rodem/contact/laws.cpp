// SPDX-License-Identifier: MIT
// The closed forms and numerical inversions of the normal laws.
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "rodem/contact/hertz.hpp"
#include "rodem/contact/kernel.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/contact/normal_laws.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem {
namespace {
constexpr double pi = std::numbers::pi;

/// Invert a decreasing function e(x) on [lo, hi] by bisection to round-off.
template <class F>
double invert_decreasing(F&& e_of, double e, double lo, double hi) {
    for (int it = 0; it < 200 && hi - lo > 1e-13 * (1.0 + hi); ++it) {
        const double mid = 0.5 * (lo + hi);
        (e_of(mid) > e ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double pair_restitution(const MaterialSpec& a, const MaterialSpec& b) { return std::sqrt(a.restitution * b.restitution); }

/// k_t / k_n: the material's own, else its law's default.
double tangential_ratio(const MaterialSpec& m) {
    if (m.tangential_stiffness_ratio >= 0.0) return m.tangential_stiffness_ratio;
    return NormalLaws::default_tangential_ratio(m);
}
}  // namespace

LinearDashpot LinearDashpot::mix(const MaterialSpec& a, const MaterialSpec& b) {
    return from_restitution(2.0 / (1.0 / a.stiffness + 1.0 / b.stiffness), pair_restitution(a, b));
}

Hertz Hertz::mix(const MaterialSpec& a, const MaterialSpec& b) {
    auto c = [](const MaterialSpec& m) { return (1 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus; };
    return from_restitution(1.0 / (c(a) + c(b)), pair_restitution(a, b));
}

PairFriction PairFriction::mix(const MaterialSpec& a, const MaterialSpec& b) {
    return {std::sqrt(a.friction * b.friction), 0.5 * (tangential_ratio(a) + tangential_ratio(b)),
            0.5 * (a.tangential_damping_ratio + b.tangential_damping_ratio)};
}

double LinearDashpot::restitution_for_zeta(double z) {
    if (z <= 0.0) return 1.0;
    if (z < 1.0) {
        const double w = std::sqrt(1.0 - z * z);  // omega / omega0, with eta / omega0 = z
        return std::exp(-(z / w) * (pi - std::atan2(2.0 * z * w, w * w - z * z)));
    }
    // Overdamped: x = A (exp(-l1 t) - exp(-l2 t)); the force vanishes at t_c = 2 ln(l2/l1)/(l2 - l1),
    // which gives e = r^((1 + r)/(1 - r)) with r = l1/l2 (-> exp(-2) at critical damping).
    const double sq = std::sqrt(z * z - 1.0);
    const double r = (z - sq) / (z + sq);
    if (1.0 - r < 1e-9) return std::exp(-2.0);
    return std::pow(r, (1.0 + r) / (1.0 - r));
}

double LinearDashpot::zeta_for_restitution(double e) {
    if (!(e > 0.0 && e <= 1.0)) throw std::invalid_argument("restitution must be in (0, 1]");
    if (e == 1.0) return 0.0;
    double hi = 1.0;
    while (restitution_for_zeta(hi) > e) hi *= 2.0;
    return invert_decreasing(restitution_for_zeta, e, 0.0, hi);
}

double LinearDashpot::contact_time(double m_eff, double, double) const {
    const double w0 = std::sqrt(k_n / m_eff);
    if (zeta < 1.0 - 1e-9) {
        const double w = w0 * std::sqrt(1.0 - zeta * zeta);
        const double eta = zeta * w0;
        return (pi - std::atan2(2.0 * eta * w, w * w - eta * eta)) / w;
    }
    if (zeta <= 1.0 + 1e-9) return 2.0 / w0;  // critical damping
    const double sq = w0 * std::sqrt(zeta * zeta - 1.0), l1 = zeta * w0 - sq, l2 = zeta * w0 + sq;
    return 2.0 * std::log(l2 / l1) / (l2 - l1);
}

void Hertz::scaled_impact(double c, double& e, double& tau_c) {
    // x'' = -max(0, x^1.5 + c x^0.25 x'), x(0) = 0, x'(0) = 1. Classical RK4 with a fine step;
    // the end (force back to zero while separating) is located by linear interpolation.
    auto acc = [c](double x, double v) {
        if (x <= 0.0) return 0.0;
        const double f = x * std::sqrt(x) + c * std::sqrt(std::sqrt(x)) * v;
        return f > 0.0 ? -f : 0.0;
    };
    auto force = [c](double x, double v) {
        return x <= 0.0 ? -1.0 : x * std::sqrt(x) + c * std::sqrt(std::sqrt(x)) * v;
    };
    const double h = 2e-5;
    double x = 0.0, v = 1.0, t = 0.0;
    for (long step = 0; step < 100000000; ++step) {
        const double k1x = v, k1v = acc(x, v);
        const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
        const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
        const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
        const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
        const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        if (vn < 0.0 && force(xn, vn) <= 0.0) {
            const double f0 = force(x, v), f1 = force(xn, vn);
            const double theta = f0 / (f0 - f1);
            e = -(v + theta * (vn - v));
            tau_c = t + theta * h;
            return;
        }
        x = xn, v = vn, t += h;
    }
    throw std::runtime_error("Hertz scaled impact did not end");
}

double Hertz::c_for_restitution(double e) {
    if (!(e > 0.0 && e <= 1.0)) throw std::invalid_argument("restitution must be in (0, 1]");
    if (e == 1.0) return 0.0;
    static std::mutex mutex;
    static std::map<double, double> cache;
    std::lock_guard lock(mutex);
    if (auto it = cache.find(e); it != cache.end()) return it->second;
    auto e_of = [](double c) {
        double ee, tc;
        scaled_impact(c, ee, tc);
        return ee;
    };
    double hi = 1.0;
    while (e_of(hi) > e) hi *= 2.0;
    const double c = invert_decreasing(e_of, e, 0.0, hi);
    cache[e] = c;
    return c;
}

double Hertz::contact_time(double m_eff, double v, double r_star) const {
    double e, tau_c;
    scaled_impact(c, e, tau_c);
    const double delta0 = std::pow(m_eff * v * v / k_h(r_star), 0.4);
    return tau_c * delta0 / v;
}

}  // namespace rodem
