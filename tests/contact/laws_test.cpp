// SPDX-License-Identifier: MIT
// Normal laws: the restitution and contact time closed forms (clipped linear dashpot) and the
// numerical inversion (Hertz) against an independent fine integration of the same 1-DOF contact;
// how the laws mix two materials, and the table of the law a scene names.
#include <boost/test/unit_test.hpp>
#include <algorithm>
#include <cmath>

#include "rodem/contact/hertz.hpp"
#include "rodem/contact/kernel.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/contact/normal_laws.hpp"

using namespace rodem;

namespace {
/// Semi-implicit Euler with a tiny step on m x'' = -F(x, x'), from x = 0 at speed v; returns the
/// rebound speed ratio and the contact time.
template <class Force>
void integrate(Force&& force, double m, double v, double dt, double& e, double& t_c) {
    double x = 0, u = v, t = 0;
    for (;;) {
        const double f = force(x, u);
        u -= f / m * dt;
        x += u * dt;
        t += dt;
        if (u < 0 && (x <= 0 || force(x, u) <= 0)) break;
    }
    e = -u / v;
    t_c = t;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(laws)

BOOST_AUTO_TEST_CASE(linear_zeta_inverts_restitution) {
    for (double e : {0.1, 0.5, 0.8, 0.95, 0.999}) {
        const double z = LinearDashpot::zeta_for_restitution(e);
        BOOST_TEST(LinearDashpot::restitution_for_zeta(z) == e, boost::test_tools::tolerance(1e-10));
    }
    BOOST_TEST(LinearDashpot::zeta_for_restitution(1.0) == 0.0);
}

BOOST_AUTO_TEST_CASE(linear_clipped_closed_form_matches_integration) {
    for (double e : {0.3, 0.8}) {
        const auto law = LinearDashpot::from_restitution(2e5, e);
        const double m = 1e-5, v = 1.0;
        const double gamma = law.damping_for_restitution(m);
        double e_num, t_num;
        integrate([&](double x, double u) { return x > 0 ? std::max(0.0, law.k_n * x + gamma * u) : 0.0; }, m, v,
                  law.contact_time(m) * 1e-6, e_num, t_num);
        BOOST_TEST(e_num == e, boost::test_tools::tolerance(1e-4));
        BOOST_TEST(t_num == law.contact_time(m), boost::test_tools::tolerance(1e-4));
    }
}

BOOST_AUTO_TEST_CASE(hertz_restitution_and_speed_independence) {
    for (double e : {0.5, 0.8}) {
        const auto law = Hertz::from_restitution(1e7, e);
        const double m = 1e-5, r = 0.25e-3;
        for (double v : {0.1, 3.0}) {
            double e_num, t_num;
            const double g = law.damping_for_restitution(m, r);
            const double k = law.k_h(r);
            integrate([&](double x, double u) {
                          return x > 0 ? std::max(0.0, k * std::pow(x, 1.5) + g * std::pow(x, 0.25) * u) : 0.0;
                      },
                      m, v, law.contact_time(m, v, r) * 1e-6, e_num, t_num);
            BOOST_TEST(e_num == e, boost::test_tools::tolerance(2e-4));
            BOOST_TEST(t_num == law.contact_time(m, v, r), boost::test_tools::tolerance(2e-4));
        }
    }
}

BOOST_AUTO_TEST_CASE(every_power_law_rebounds_as_the_linear_law) {
    // F = A x^p + c sqrt(m A) x^((p-1)/2) x' rebounds with the linear clipped law's e at
    // c' = c sqrt(2 / (p+1)) (its phase plane in s = sqrt(2/(p+1)) x^((p+1)/2) is the linear one),
    // the rule the compound damping rests on (docs/model.md).
    for (double e : {0.5, 0.8}) {
        const double two_zeta = 2.0 * LinearDashpot::zeta_for_restitution(e);
        BOOST_TEST(Hertz::c_for_restitution(e) == two_zeta * std::sqrt(1.25), boost::test_tools::tolerance(1e-5));
        for (double p : {1.0, 2.0, 3.0}) {
            const double A = 1e6, m = 1e-5, v = 1.0, c = two_zeta * std::sqrt(0.5 * (p + 1.0));
            const double x0 = std::pow(m * v * v / A, 1.0 / (p + 1.0));
            double e_num, t_num;
            integrate([&](double x, double u) {
                          return x > 0 ? std::max(0.0, A * std::pow(x, p) + c * std::sqrt(m * A) * std::pow(x, 0.5 * (p - 1.0)) * u) : 0.0;
                      },
                      m, v, 2e-6 * x0 / v, e_num, t_num);
            BOOST_TEST(e_num == e, boost::test_tools::tolerance(2e-4));
        }
    }
}

BOOST_AUTO_TEST_CASE(window_average_is_exact_for_linear_overlap) {
    // Over a step in which the contact starts, the force is the exact average of
    // k (delta + v tau) + gamma v over the part of the window with positive overlap.
    const auto law = LinearDashpot::from_restitution(2e5, 0.8);
    const double m = 1e-5, v = 1.0, dt = 1e-7, gamma = law.damping_for_restitution(m);
    const double delta = -0.2 * v * dt;  // touches 0.2 dt after the window's centre
    const NormalResult r = law.force(delta, v, dt, m, 0);
    const double t0 = 0.2 * dt, t1 = 0.5 * dt;
    const double exact = (0.5 * law.k_n * v * (t1 - t0) * (t1 - t0) + gamma * v * (t1 - t0)) / dt;
    BOOST_TEST(r.force == exact, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(r.active == 0.3, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(law.force(-0.6 * v * dt, v, dt, m, 0).active == 0.0);
}

// The stiffness and damping a force evaluation hands to the tangential law are the laws' closed
// forms at max(delta, 0), bit for bit (the force pass relies on it to stay as it was), in full
// and partial windows, approaching and separating.
BOOST_AUTO_TEST_CASE(force_carries_the_tangent_stiffness_and_damping) {
    const double m = 1e-5, dt = 1e-6, r = 5e-4;
    const auto lin = LinearDashpot::from_restitution(2e5, 0.5);
    const auto hz = Hertz::from_restitution(1e7 / (2 * (1 - 0.09)), 0.5);
    int checked = 0;
    for (double delta : {2e-6, 5e-8, -2e-7, 1e-5})
        for (double v : {0.3, -0.3, 0.0}) {
            const NormalResult a = lin.force(delta, v, dt, m, r);
            if (a.active > 0.0) {
                BOOST_TEST(a.stiffness == lin.stiffness(std::max(delta, 0.0), r));
                BOOST_TEST(a.damping * a.damping_scale == lin.damping_for_restitution(m));
                ++checked;
            }
            const NormalResult b = hz.force(delta, v, dt, m, r);
            if (b.active > 0.0) {
                const double dpos = std::max(delta, 0.0);
                BOOST_TEST(b.stiffness == hz.stiffness(dpos, r));
                BOOST_TEST(b.damping == hz.damping_for_restitution(m, r));
                BOOST_TEST(b.damping_scale == std::sqrt(std::sqrt(dpos)));
                ++checked;
                if (b.active < 1.0) ++checked;  // partial windows are among them
            }
        }
    BOOST_TEST(checked >= 12);
}

BOOST_AUTO_TEST_CASE(laws_mix_two_materials) {
    MaterialSpec a, b;
    a.stiffness = 1e4, b.stiffness = 3e4;
    a.youngs_modulus = 1e7, b.youngs_modulus = 4e7;
    a.poisson_ratio = 0.2, b.poisson_ratio = 0.4;
    a.restitution = 0.9, b.restitution = 0.4;
    a.friction = 0.5, b.friction = 0.2;
    a.tangential_damping_ratio = 0.3, b.tangential_damping_ratio = 0.1;
    a.contact = b.contact = "hertz";
    // Springs in series, the geometric mean of e (so the pair's e is between the two).
    const LinearDashpot l = LinearDashpot::mix(a, b);
    BOOST_TEST(l.k_n == 2.0 / (1.0 / 1e4 + 1.0 / 3e4), boost::test_tools::tolerance(1e-15));
    BOOST_TEST(LinearDashpot::restitution_for_zeta(l.zeta) == 0.6, boost::test_tools::tolerance(1e-9));
    // Hertz: 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b.
    const Hertz h = Hertz::mix(a, b);
    BOOST_TEST(h.E_star == 1.0 / (0.96 / 1e7 + 0.84 / 4e7), boost::test_tools::tolerance(1e-15));
    BOOST_TEST(h.c == Hertz::c_for_restitution(0.6), boost::test_tools::tolerance(1e-12));
    // Friction: the geometric mean of mu, the means of the ratios (Mindlin's k_t / k_n for Hertz).
    const PairFriction f = PairFriction::mix(a, b);
    BOOST_TEST(f.mu == std::sqrt(0.1), boost::test_tools::tolerance(1e-15));
    BOOST_TEST(f.kt_ratio == 0.5 * (2 * 0.8 / 1.8 + 2 * 0.6 / 1.6), boost::test_tools::tolerance(1e-15));
    BOOST_TEST(f.gt_ratio == 0.2, boost::test_tools::tolerance(1e-15));
    // Symmetric in the two materials, and a material with itself is itself.
    BOOST_TEST(LinearDashpot::mix(b, a).k_n == l.k_n);
    BOOST_TEST(Hertz::mix(b, a).E_star == h.E_star);
    BOOST_TEST(LinearDashpot::mix(a, a).k_n == a.stiffness, boost::test_tools::tolerance(1e-15));
}

BOOST_AUTO_TEST_CASE(the_table_holds_the_law_the_materials_name) {
    std::vector<MaterialSpec> m(2);
    for (auto& x : m) x.stiffness = 1e4, x.youngs_modulus = 1e7, x.restitution = 0.5;
    m[1].stiffness = 2e4;
    const auto linear = NormalLaws::table(m);
    BOOST_TEST_REQUIRE(std::holds_alternative<std::vector<LinearDashpot>>(linear));
    const auto& t = std::get<std::vector<LinearDashpot>>(linear);
    BOOST_TEST_REQUIRE(t.size() == 4u);
    BOOST_TEST(t[0 * 2 + 1].k_n == LinearDashpot::mix(m[0], m[1]).k_n);  // pair (a, b) at a * n + b
    BOOST_TEST(t[1 * 2 + 1].k_n == 2e4, boost::test_tools::tolerance(1e-15));
    for (auto& x : m) x.contact = "hertz";
    BOOST_TEST(std::holds_alternative<std::vector<Hertz>>(NormalLaws::table(m)));
}

BOOST_AUTO_TEST_SUITE_END()
