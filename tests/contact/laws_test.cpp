// SPDX-License-Identifier: MIT
// Normal laws: the restitution and contact time closed forms (clipped linear dashpot) and the
// numerical inversion (Hertz) against an independent fine integration of the same 1-DOF contact.
#include <boost/test/unit_test.hpp>
#include <algorithm>
#include <cmath>

#include "rodem/contact/hertz.hpp"
#include "rodem/contact/linear_dashpot.hpp"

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

BOOST_AUTO_TEST_SUITE_END()
