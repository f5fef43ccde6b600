// SPDX-License-Identifier: MIT
// Compound contacts (contact/compound.hpp), in both dimensions: a rod landing flat, on a wall or
// on a fixed parallel rod, rebounds with e V- and no spin whatever the number of spheres that
// touch at once (members joining late included); one touching sphere gives the single-contact law
// bit for bit; the automatic time step gives a compound contact its steps_per_contact.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <string>

#include "../helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
constexpr double d = 1e-3, v_in = 2.0, e = 0.8;

/// A rod of `spheres` spheres `spacing` apart (or a capsule of that tip-to-tip length) with its
/// axis at beta from the vertical, its lowest point `gap` above z = 0 (3D) / y = 0 (2D), falling
/// at v_in.
std::string rod(int dim, const std::string& model, int spheres, double spacing, double beta_deg, double base,
                bool fixed = false, double speed = v_in) {
    const double b = beta_deg * M_PI / 180.0;
    const double L = (spheres - 1) * spacing;
    const double up = base + 0.5 * d + 0.5 * L * std::cos(b);
    std::string t = "[[rod]]\nmaterial = \"m\"\nmodel = \"" + model + "\"\ndiameter = " + std::to_string(d) + "\n";
    if (model == "spherocylinder")
        t += "length = " + std::to_string(L) + "\n";
    else
        t += "spheres = " + std::to_string(spheres) + "\nspacing = " + std::to_string(spacing) + "\n";
    return t + "position = " + vec(dim, 0.0, up) + "\naxis = " + vec(dim, std::sin(b), std::cos(b)) +
           (fixed ? "\nfixed = true\n" : "\nvelocity = " + vec(dim, 0.0, -speed) + "\n");
}

std::string scene(int dim, const std::string& law, const std::string& bodies, bool wall, const std::string& sim = "") {
    const std::string mat = law == "hertz" ? "contact = \"hertz\"\nyoungs_modulus = 1.0e8\npoisson_ratio = 0.3\n"
                                           : "stiffness = 2.0e5\n";
    std::string t = simulation(dim, 1e-3, "steps_per_contact = 50\n" + sim) +
                    "[[material]]\nname = \"m\"\ndensity = 2500.0\nrestitution = " + std::to_string(e) + "\n" + mat +
                    bodies;
    return wall ? t + floor_wall(dim) : t;
}

struct Landing {
    double V = 0.0;      ///< vertical velocity after the contact [m/s]
    double spin = 0.0;   ///< |omega| L/2 [m/s]
    int touching = 0;    ///< most sphere contacts pushing at once
    long steps = 0;      ///< steps with a pushing contact
};

/// Steps body `b` of the scene through its first contact.
template <int D>
Landing land(const Scene& sc, int b = 0, DampingMassKind dm = DampingMassKind::contact) {
    Scene s = sc;
    for (auto& m : s.materials) m.damping_mass = dm;
    Solver<D> solver(s);
    Landing r;
    bool touched = false;
    for (long k = 0; k < 1000000; ++k) {
        solver.step();
        const int n = solver.n_active_contacts();
        if (n > 0) {
            touched = true;
            ++r.steps;
            r.touching = std::max(r.touching, n);
        } else if (touched) {
            break;
        }
    }
    BOOST_REQUIRE(touched);
    const auto& B = solver.bodies();
    r.V = B.v[b][D - 1];
    const double half = 0.5 * B.shape[b].L();
    if constexpr (D == 3)
        r.spin = B.w[b].norm() * half;
    else
        r.spin = std::abs(B.w[b]) * half;
    return r;
}

template <int D>
Landing land_text(const std::string& text, int b = 0, DampingMassKind dm = DampingMassKind::contact) {
    return land<D>(load_scene_from_string(text, "compound.toml"), b, dm);
}

void check_flat(const Landing& r, double tol, const std::string& what) {
    BOOST_TEST_MESSAGE(what << ": V+ / (e V-) - 1 = " << r.V / (e * v_in) - 1.0 << ", spin / V- = " << r.spin / v_in
                            << ", " << r.touching << " contacts, " << r.steps << " steps");
    BOOST_TEST(std::abs(r.V / (e * v_in) - 1.0) < tol, what);
    BOOST_TEST(r.spin / v_in < 0.005, what);
}
}  // namespace

BOOST_AUTO_TEST_SUITE(compound)

BOOST_AUTO_TEST_CASE_TEMPLATE(flat_on_wall_rebounds_with_e, T, Dims) {
    constexpr int D = T::value;
    const double gap = 10e-6;
    struct Model {
        std::string name;
        int n;
        double s;
        int touching;  // spheres that land at once
    };
    for (const Model& m : {Model{"superposed", 21, 0.5e-3, 21}, Model{"superposed", 91, 0.1e-3, 91},
                           Model{"bumpy", 11, 1e-3, 11}, Model{"spherocylinder", 21, 0.5e-3, 2}}) {
        const std::string what = std::to_string(D) + "D " + m.name + " N = " + std::to_string(m.n);
        const Landing r = land_text<D>(scene(D, "linear", rod(D, m.name, m.n, m.s, 90.0, gap), true));
        BOOST_TEST(r.touching == m.touching, what);
        check_flat(r, 0.005, what);
        // Each contact tuned alone: the damping ratio grows like sqrt(n).
        if (m.touching > 2) {
            const Landing alone =
                land_text<D>(scene(D, "linear", rod(D, m.name, m.n, m.s, 90.0, gap), true), 0, DampingMassKind::isolated);
            BOOST_TEST(alone.V < 0.8 * r.V, what << " isolated: " << alone.V);
        }
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(flat_on_wall_hertz, T, Dims) {
    constexpr int D = T::value;
    for (const auto& [model, n, s] : {std::tuple{"superposed", 21, 0.5e-3}, std::tuple{"spherocylinder", 21, 0.5e-3}}) {
        const std::string what = std::to_string(D) + "D Hertz " + model;
        check_flat(land_text<D>(scene(D, "hertz", rod(D, model, n, s, 90.0, 10e-6), true)), 0.01, what);
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(flat_on_parallel_rod, T, Dims) {
    constexpr int D = T::value;
    // The fixed rod's top at z = d; the falling rod's lowest point 10 um above it.
    for (const auto& [model, n, s] : {std::tuple{"superposed", 21, 0.5e-3}, std::tuple{"superposed", 41, 0.25e-3},
                                      std::tuple{"bumpy", 11, 1e-3}, std::tuple{"spherocylinder", 21, 0.5e-3}}) {
        const std::string what = std::to_string(D) + "D " + model + " on a parallel rod";
        const std::string bodies = rod(D, model, n, s, 90.0, d + 10e-6) + rod(D, model, n, s, 90.0, 0.0, true);
        check_flat(land_text<D>(scene(D, "linear", bodies, false)), 0.005, what);
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(hertz_aligned_rods_with_late_members, T, Dims) {
    constexpr int D = T::value;
    // alpha = 0.9 rods landing flat on an aligned alpha = 0.9 rod (Hertz, E = 1e8 Pa): the
    // staggered sphere pairs, 5 um further apart, join partway through the impact at smaller
    // overlaps. The pair's force-overlap curve is then steeper than delta^1.5, and the compound
    // damping follows its local exponent (damped as plain Hertz it rebounded about 1.2 % low).
    const std::string bodies = rod(D, "superposed", 41, 0.1e-3, 90.0, d + 10e-6) + rod(D, "superposed", 41, 0.1e-3, 90.0, 0.0, true);
    const Landing r = land_text<D>(scene(D, "hertz", bodies, false));
    BOOST_TEST(r.touching > 41);  // (the staggered pairs joined)
    check_flat(r, 0.005, std::to_string(D) + "D Hertz alpha = 0.9 on an aligned rod");
}

BOOST_AUTO_TEST_CASE(steepness_factor_is_one_for_equal_members_and_bounded) {
    BOOST_TEST(Compound<3>::steepness_factor(1.5, 1.0) == 1.0);
    BOOST_TEST(Compound<3>::steepness_factor(1.0, 1.0) == 1.0);
    // w(p0) / w(p) with w(p) = (p + 1) / (2 p): p = 3 on a Hertz law.
    BOOST_TEST(Compound<3>::steepness_factor(1.5, 2.0) == (2.5 / 3.0) / (4.0 / 6.0), boost::test_tools::tolerance(1e-14));
    BOOST_TEST(Compound<3>::steepness_factor(1.0, 1e12) < 2.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(one_contact_is_the_single_contact_law, T, Dims) {
    constexpr int D = T::value;
    // At 45 deg one sphere touches at a time: compound and isolated damping are the same law,
    // bit for bit.
    const Scene s = load_scene_from_string(scene(D, "linear", rod(D, "superposed", 21, 0.5e-3, 45.0, 10e-6), true), "a");
    const Landing a = land<D>(s, 0, DampingMassKind::contact);
    const Landing b = land<D>(s, 0, DampingMassKind::isolated);
    BOOST_TEST(a.touching == 1);
    BOOST_TEST(a.V == b.V);
    BOOST_TEST(a.spin == b.spin);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(time_step_counts_compound_contacts, T, Dims) {
    constexpr int D = T::value;
    // alpha = 0.9 rods landing flat on each other: the automatic dt gives the compound contact
    // about steps_per_contact steps, not the 4-5 a single contact's dt would.
    const std::string bodies =
        rod(D, "superposed", 41, 0.1e-3, 90.0, d + 10e-6, false, 0.2) + rod(D, "superposed", 41, 0.1e-3, 90.0, 0.0, true);
    const Scene sc = load_scene_from_string(scene(D, "linear", bodies, false), "pile.toml");
    Solver<D> solver(sc);
    BOOST_TEST(solver.contact_time_compound() < solver.contact_time_single());
    BOOST_TEST(solver.dt() == solver.contact_time_min() / 50.0);
    const Landing r = land<D>(sc);
    BOOST_TEST_MESSAGE(D << "D alpha = 0.9 on a parallel rod: " << r.steps << " steps in contact, " << r.touching
                         << " contacts; single-contact dt would give "
                         << r.steps * solver.dt() / (solver.contact_time_single() / 50.0));
    BOOST_TEST(r.touching >= 41);
    BOOST_TEST(r.steps >= 40);
}

BOOST_AUTO_TEST_SUITE_END()
