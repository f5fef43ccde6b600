// SPDX-License-Identifier: MIT
// Single-body impacts against closed forms (docs/model.md), for both dimensions: restitution of a
// normal impact (linear and Hertz) and its second order in dt, energy over many e = 1 impacts,
// gross-sliding oblique impact, a sphere rocking on its tangential spring (second order in dt),
// and the paper's drop-and-bounce at beta = 45 deg (Eq. 2/3).
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "../helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
constexpr double d = 1e-3;

template <int D>
typename Space<D>::Vec up() {
    typename Space<D>::Vec u = Space<D>::Vec::Zero();
    u[D - 1] = 1.0;
    return u;
}

/// Run until the first contact has ended (contacts went > 0 then back to 0), plus one step.
template <int D>
void through_first_contact(Solver<D>& s, long max_steps = 1000000) {
    bool touched = false;
    for (long k = 0; k < max_steps; ++k) {
        s.step();
        if (s.n_active_contacts() > 0) touched = true;
        else if (touched) return;
    }
    BOOST_FAIL("contact did not end");
}

template <int D>
std::string sphere_on_floor(double v_n, double v_t, const std::string& mat, double spc, double duration = 1) {
    return simulation(D, duration, "steps_per_contact = " + std::to_string(spc)) + mat +
           "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = " + vec(D, 0, 0.5e-3 + 2e-6) +
           "\nvelocity = " + vec(D, v_t, -v_n) + "\n" + floor_wall(D);
}

template <int D>
double restitution_error(const std::string& mat, double spc) {
    auto s = make_solver<D>(sphere_on_floor<D>(1.0, 0.0, mat, spc));
    through_first_contact(s);
    return std::abs(s.bodies().v[0].dot(up<D>()) - 0.8);
}
}  // namespace

BOOST_AUTO_TEST_SUITE(impact)

BOOST_AUTO_TEST_CASE_TEMPLATE(normal_impact_restitution_linear, T, Dims) {
    const double e50 = restitution_error<T::value>(material(), 50);
    const double e100 = restitution_error<T::value>(material(), 100);
    BOOST_TEST_MESSAGE("linear: |e_sim - e| = " << e50 << " (50 steps/contact), " << e100 << " (100)");
    BOOST_TEST(e50 < 5e-4);
    BOOST_TEST(e50 / e100 > 3.0);  // second order in dt: the onset is placed inside the step
}

BOOST_AUTO_TEST_CASE_TEMPLATE(normal_impact_restitution_hertz, T, Dims) {
    const std::string hertz =
        "[[material]]\nname = \"m\"\ndensity = 2500.0\ncontact = \"hertz\"\nyoungs_modulus = 1e7\n"
        "poisson_ratio = 0.3\nrestitution = 0.8\n";
    const double e50 = restitution_error<T::value>(hertz, 50);
    const double e200 = restitution_error<T::value>(hertz, 200);
    BOOST_TEST_MESSAGE("hertz: |e_sim - e| = " << e50 << " (50), " << e200 << " (200)");
    BOOST_TEST(e50 < 1e-3);
    BOOST_TEST(e200 < e50 / 6.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(elastic_impacts_conserve_energy, T, Dims) {
    constexpr int D = T::value;
    // A rotating rod between a floor and a ceiling, e = 1, no gravity: about 100 impacts.
    const std::string text =
        simulation(D, 0.1, "steps_per_contact = 50") + material("", 1.0) +
        "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " +
        vec(D, 0, 2.5e-3) + "\naxis = " + vec(D, 1.0, 0.3) + "\nvelocity = " + vec(D, 0.3, -2.0) +
        (D == 3 ? "\nangular_velocity = [3.0, 40.0, 5.0]\n" : "\nangular_velocity = 40.0\n") + floor_wall(D) +
        "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + vec(D, 0, 5e-3) + "\nnormal = " + vec(D, 0, -1) + "\n";
    auto s = make_solver<D>(text);
    const double e0 = s.kinetic_energy();
    int impacts = 0;
    bool touching = false;
    double worst = 0.0;
    while (s.time() < 0.1) {
        s.step();
        const bool now = s.n_active_contacts() > 0;
        if (now && !touching) ++impacts;
        touching = now;
        if (!now) worst = std::max(worst, std::abs(s.kinetic_energy() - e0) / e0);
    }
    BOOST_TEST_MESSAGE("e = 1: " << impacts << " impacts, worst relative energy error between impacts " << worst);
    BOOST_TEST(impacts >= 50);
    BOOST_TEST(worst < 1e-3);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(gross_sliding_oblique_impact, T, Dims) {
    constexpr int D = T::value;
    const double mu = 0.3, e = 0.8, vn = 1.0, vt = 5.0;
    auto s = make_solver<D>(sphere_on_floor<D>(vn, vt, material("friction = 0.3"), 100));
    through_first_contact(s);
    const double vt_theory = vt - mu * (1 + e) * vn;
    // Solid sphere: I = 2/5 m r^2; disk: I = 1/2 m r^2 (2D).
    const double inertia_factor = D == 3 ? 0.4 : 0.5;
    const double w_theory = mu * (1 + e) * vn / (inertia_factor * 0.5 * d);
    double w;
    if constexpr (D == 3)
        w = s.bodies().w[0].norm();
    else
        w = std::abs(s.bodies().w[0]);
    BOOST_TEST_MESSAGE(D << "D sliding: v_t+ " << s.bodies().v[0][0] << " (theory " << vt_theory << "), omega+ " << w
                          << " (theory " << w_theory << ")");
    BOOST_TEST(s.bodies().v[0][0] == vt_theory, boost::test_tools::tolerance(1e-3));
    // The torque arm is r - delta/2 (the contact point sits mid-overlap), so finite stiffness
    // costs O(delta / r), here about 0.2 %; the tangential impulse itself is exact to 1e-5.
    BOOST_TEST(w == w_theory, boost::test_tools::tolerance(4e-3));
    BOOST_TEST(s.bodies().v[0].dot(up<D>()) == e * vn, boost::test_tools::tolerance(1e-3));
}

namespace {
/// A sphere resting on the floor (gravity g, at its static overlap) is given a tangential speed
/// v0 and sticks: its spring k_t and its inertia make a harmonic oscillator of the contact
/// point, omega^2 = k_t (1/m + l^2/I) with the lever l = r - delta/2, and the centre's speed is
/// v0 (1 - kappa (1 - cos omega t)), kappa = k_t / (m omega^2). Returns the largest deviation
/// from it over `periods` periods, relative to the swing 2 kappa v0.
template <int D>
double rocking_error(double spc, double periods) {
    const double g = 100.0, v0 = 1e-4, r = 0.5e-3, k_n = 2.0e5;
    auto text = [&](double z) {
        return simulation(D, 1.0, fmt::format("steps_per_contact = {}\ngravity = {}", spc, vec(D, 0, -g))) +
               material("friction = 0.5") + "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\n" +
               fmt::format("position = {}\nvelocity = {}\n", D == 3 ? fmt::format("[0, 0, {:.17g}]", z)
                                                                      : fmt::format("[0, {:.17g}]", z),
                           vec(D, v0, 0)) +
               floor_wall(D);
    };
    const double m = make_solver<D>(text(r)).bodies().mass[0];
    const double delta = m * g / k_n;
    auto s = make_solver<D>(text(r - delta));
    double I;
    if constexpr (D == 3)
        I = s.bodies().inertia[0][0];
    else
        I = s.bodies().inertia[0];
    const double l = r - 0.5 * delta, k_t = 2.0 / 7.0 * k_n;
    const double omega = std::sqrt(k_t * (1.0 / m + l * l / I)), kappa = k_t / (m * omega * omega);
    double worst = 0.0;
    while (s.time() < periods * 2.0 * std::numbers::pi / omega) {
        s.step();
        const double v = v0 * (1.0 - kappa * (1.0 - std::cos(omega * s.time())));
        worst = std::max(worst, std::abs(s.bodies().v[0][0] - v) / (2.0 * kappa * v0));
    }
    return worst;
}
}  // namespace

// The spring stretches by what the contact points moved over the step (the half-step
// velocities): the rocking is second order in dt. (The force time's velocity makes it first.)
BOOST_AUTO_TEST_CASE_TEMPLATE(sticking_sphere_rocks_at_second_order, T, Dims) {
    const double e20 = rocking_error<T::value>(20, 10), e40 = rocking_error<T::value>(40, 10);
    BOOST_TEST_MESSAGE(T::value << "D rocking on the tangential spring, 10 periods: worst error " << e20
                                << " of the swing (20 steps per contact), " << e40 << " (40)");
    BOOST_TEST(e20 < 0.05);
    BOOST_TEST(e20 / e40 > 3.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(drop_bounce_paper_case_45_degrees, T, Dims) {
    constexpr int D = T::value;
    auto scene = load_scene(std::string(RODEM_SOURCE_DIR) + (D == 3 ? "/data/drop_bounce_3d.toml" : "/data/drop_bounce_2d.toml"));
    Solver<D> s(scene);
    const double M = s.bodies().mass[0];
    double I;
    if constexpr (D == 3)
        I = s.bodies().inertia[0][0];
    else
        I = s.bodies().inertia[0];
    const double L = 10e-3, beta = std::numbers::pi / 4, e = 0.8, V = 2.0, a = 0.5 * L * std::sin(beta);
    const double w_th = M * a * (1 + e) * V / (I + M * a * a);  // Eq. 2
    const double v_th = e * V - a * w_th;                       // Eq. 3, upward positive
    through_first_contact(s);
    double w;
    if constexpr (D == 3)
        w = s.bodies().w[0].norm();
    else
        w = std::abs(s.bodies().w[0]);
    const double v_err = std::abs(s.bodies().v[0].dot(up<D>()) - v_th) / V;
    const double w_err = std::abs(w - w_th) / w_th;
    BOOST_TEST_MESSAGE(D << "D beta = 45: V+ error " << v_err * 100 << " % of V-, omega+ error " << w_err * 100 << " %");
    BOOST_TEST(v_err < 0.01);
    BOOST_TEST(w_err < 0.01);
}

BOOST_AUTO_TEST_SUITE_END()
