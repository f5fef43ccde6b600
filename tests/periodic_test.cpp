// SPDX-License-Identifier: MIT
// Periodic boundaries: a body crossing the box face is wrapped and keeps its motion; two
// spheres touching across the face collide as if the box were not there; a pour sees the bodies
// across the face.
#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

BOOST_AUTO_TEST_SUITE(periodic)

BOOST_AUTO_TEST_CASE_TEMPLATE(collision_across_the_face_equals_collision_inside, T, Dims) {
    constexpr int D = T::value;
    // Two equal spheres approaching head-on along x: elastic exchange of velocities, whether they
    // meet in the middle of a big box or across the periodic face of a small one.
    auto scene = [](double x0, double x1) {
        return simulation(D, 2e-4, "steps_per_contact = 50") + material("", 1.0) +
               "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = " + vec(D, x0, 0) +
               "\nvelocity = " + vec(D, 1.0, 0) + "\n[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\n" +
               "position = " + vec(D, x1, 0) + "\nvelocity = " + vec(D, -1.0, 0) + "\n";
    };
    using Vec = typename Space<D>::Vec;
    auto inside = make_solver<D>(scene(4.4e-3, 5.6e-3));
    auto across = make_solver<D>(scene(9.4e-3, 0.6e-3));  // gap of 0.2 mm across x = 10 mm
    std::array<bool, D> p{};
    p[0] = true;
    Vec lo = Vec::Constant(-1.0), hi = Vec::Constant(1.0);
    lo[0] = 0.0, hi[0] = 10e-3;
    across.set_periodic(p, lo, hi);
    while (inside.time() < 2e-4) inside.step(), across.step();
    BOOST_TEST(inside.bodies().v[0][0] == -1.0, boost::test_tools::tolerance(1e-5));
    BOOST_TEST(across.bodies().v[0][0] == inside.bodies().v[0][0], boost::test_tools::tolerance(1e-9));
    BOOST_TEST(across.bodies().v[1][0] == inside.bodies().v[1][0], boost::test_tools::tolerance(1e-9));
    // Bodies are wrapped at neighbour rebuilds: in between, at most half a skin outside the box.
    const double slack = 0.5 * across.neighbors().skin;
    for (int b = 0; b < 2; ++b) {
        BOOST_TEST(across.bodies().x[b][0] >= -slack);
        BOOST_TEST(across.bodies().x[b][0] < 10e-3 + slack);
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(a_pour_sees_the_bodies_across_the_face, T, Dims) {
    constexpr int D = T::value;
    // A sphere at x = 9.7 mm of a box periodic over [0, 10 mm]: a sphere poured at x = 0.3 mm
    // overlaps it across the face (0.6 mm apart, 1 mm diameters), one at x = 2 mm does not;
    // with the face closed (no periodic axis) neither does. Before the lists' first build and
    // after it.
    using Vec = typename Space<D>::Vec;
    auto s = make_solver<D>(simulation(D, 1e-4, "time_step = 1e-6") + material("", 1.0) +
                            "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = " +
                            vec(D, 9.7e-3, 0) + "\n");
    auto at = [](double x) {
        Vec p = Vec::Zero();
        p[0] = x;
        return p;
    };
    BOOST_TEST(!s.overlaps_anything(at(0.3e-3), 0.5e-3, 0.0));
    std::array<bool, D> p{};
    p[0] = true;
    Vec lo = Vec::Constant(-1.0), hi = Vec::Constant(1.0);
    lo[0] = 0.0, hi[0] = 10e-3;
    s.set_periodic(p, lo, hi);
    for (int k = 0; k < 2; ++k) {
        BOOST_TEST(s.overlaps_anything(at(0.3e-3), 0.5e-3, 0.0));
        BOOST_TEST(!s.overlaps_anything(at(2e-3), 0.5e-3, 0.0));
        // A rod's core across the face (a capsule's segment test).
        BOOST_TEST(s.overlaps_anything(at(0.8e-3), Vec::Unit(0), 0.5e-3, 0.5e-3, 0.0));
        s.step();
    }
}

BOOST_AUTO_TEST_SUITE_END()
