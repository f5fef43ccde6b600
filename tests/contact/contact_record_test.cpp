// SPDX-License-Identifier: MIT
// The force pass's contact list (Solver::record_contacts): listing changes no result, and the
// listed forces are the ones the bodies got (each body's force is gravity plus its contacts'),
// for superposed rods and capsules on a floor and on each other, with friction.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "../helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
/// A superposed rod lying on the floor, a capsule across it and a tilted rod resting on both.
std::string pile(int dim) {
    std::string s = simulation(dim, 1.0, "steps_per_contact = 30\ngravity = " + vec(dim, 0.0, -9.81)) +
                    material("friction = 0.4", 0.2) + floor_wall(dim);
    auto rod = [&](const std::string& model, double x, double z, const std::string& axis) {
        s += "[[rod]]\nmaterial = \"m\"\nmodel = \"" + model + "\"\ndiameter = 1.0e-3\n";
        s += model == "spherocylinder" ? "length = 3.0e-3\n" : "spheres = 7\nspacing = 0.5e-3\n";
        s += "position = " + vec(dim, x, z) + "\naxis = " + axis + "\nvelocity = " + vec(dim, 0.01, -0.01) + "\n";
    };
    const std::string flat = dim == 3 ? "[1.0, 0.0, 0.0]" : "[1.0, 0.0]";
    rod("superposed", 0.0, 0.5e-3 + 2e-6, flat);
    rod("spherocylinder", 0.5e-3, 1.5e-3 + 4e-6, dim == 3 ? "[0.3, 1.0, 0.0]" : "[1.0, 0.0]");
    rod("superposed", -1.0e-3, 2.8e-3, dim == 3 ? "[1.0, 0.2, 0.5]" : "[1.0, 0.5]");
    return s;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(contact_record)

BOOST_AUTO_TEST_CASE_TEMPLATE(listing_changes_no_result, D, Dims) {
    const std::string text = pile(D::value);
    auto plain = make_solver<D::value>(text);
    auto listed = make_solver<D::value>(text);
    listed.record_contacts = true;
    // (until the falling rods rest on each other: some contacts to list)
    for (int k = 0; k < 20000 && (k < 6000 || listed.recorded_contacts().size() <= 2u); ++k) plain.step(), listed.step();
    BOOST_TEST(listed.recorded_contacts().size() > 2u);
    BOOST_TEST(plain.recorded_contacts().empty());
    BOOST_TEST(plain.save_state() == listed.save_state());
}

BOOST_AUTO_TEST_CASE_TEMPLATE(listed_forces_are_the_bodies_forces, D, Dims) {
    using Vec = typename Space<D::value>::Vec;
    auto s = make_solver<D::value>(pile(D::value));
    s.record_contacts = true;
    int with_friction = 0, on_floor = 0, between = 0;
    for (int k = 0; k < 8000; ++k) {
        s.step();
        if (k % 250 != 249) continue;
        const auto& B = s.bodies();
        std::vector<Vec> sum(B.n_bodies());
        for (int b = 0; b < B.n_bodies(); ++b) sum[b] = B.mass[b] * s.gravity();
        std::vector<int> at_id(B.n_bodies() + 1, -1);  // (the records name bodies by id)
        for (int b = 0; b < B.n_bodies(); ++b) at_id[B.id[b]] = b;
        for (const auto& c : s.recorded_contacts()) {
            const Vec f = c.normal_force + c.tangential_force;
            const int bi = at_id[c.body_i], bj = c.body_j >= 0 ? at_id[c.body_j] : -1;
            sum[bi] -= f;
            if (bj >= 0) sum[bj] += f, ++between;
            else ++on_floor;
            // The parts are what they say: along the normal (pushing the bodies apart) and across it.
            BOOST_TEST(std::abs(c.normal.norm() - 1.0) < 1e-12);
            BOOST_TEST(c.normal_force.dot(c.normal) >= 0.0);
            BOOST_TEST(std::abs(c.tangential_force.dot(c.normal)) <= 1e-9 * (f.norm() + 1e-30));
            with_friction += c.tangential_force.norm() > 0.0;
            // The spheres named are the bodies' own, and the point lies between their surfaces.
            BOOST_TEST((c.sphere_i >= 0 && c.sphere_i < B.shape[bi].N));
            if (bj >= 0) BOOST_TEST((c.sphere_j >= 0 && c.sphere_j < B.shape[bj].N));
            else BOOST_TEST(c.sphere_j < static_cast<int>(s.walls().size()));
            BOOST_TEST((c.point - B.x[bi]).norm() < 0.5 * B.shape[bi].L() + 1e-3);
        }
        for (int b = 0; b < B.n_bodies(); ++b)
            BOOST_TEST((sum[b] - B.force[b]).norm() <= 1e-9 * B.mass[b] * 9.81, "body " << b << " at step " << k);
    }
    BOOST_TEST(on_floor > 0);
    BOOST_TEST(between > 0);
    BOOST_TEST(with_friction > 0);
}

BOOST_AUTO_TEST_SUITE_END()
