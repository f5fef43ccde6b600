// SPDX-License-Identifier: MIT
// Solver state: a saved and restored state continues bit for bit; bodies added and removed at
// run time; the guards stop a run that goes wrong; a removed wall stops acting at remove_at.
#include <map>

#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
/// A few frictional rods falling on a floor (pile-up, history in play).
template <int D>
std::string pile() {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material("friction = 0.5");
    for (int k = 0; k < 4; ++k)
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " +
             vec(D, 0.4e-3 * k, 1e-3 + 1.2e-3 * k) + "\naxis = " + vec(D, 1.0, 0.1 * k) + "\n";
    return t + floor_wall(D);
}
}  // namespace

BOOST_AUTO_TEST_SUITE(solver_state)

BOOST_AUTO_TEST_CASE_TEMPLATE(restore_continues_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    auto a = make_solver<D>(pile<D>());
    for (int k = 0; k < 3000; ++k) a.step();
    const std::string saved = a.save_state();
    for (int k = 0; k < 3000; ++k) a.step();
    auto b = make_solver<D>(pile<D>());
    b.load_state(saved);
    for (int k = 0; k < 3000; ++k) b.step();
    BOOST_TEST(a.time() == b.time());
    for (int i = 0; i < a.bodies().n_bodies(); ++i) {
        BOOST_TEST((a.bodies().x[i] - b.bodies().x[i]).norm() == 0.0);
        BOOST_TEST((a.bodies().v[i] - b.bodies().v[i]).norm() == 0.0);
    }
    BOOST_TEST(a.save_state() == b.save_state());
    BOOST_CHECK_THROW(b.load_state(saved.substr(0, saved.size() / 2)), std::runtime_error);
}

// Spherocylinders lying parallel hold a second spring per pair (NeighborList::pair_xi2); one
// poured in while they do has its contacts listed on their own (the extras, with their second
// springs apart too). A restart from a state saved with both continues bit for bit.
BOOST_AUTO_TEST_CASE_TEMPLATE(capsules_restore_continues_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    // (Stacked, touching from the start, damped: e = 0.1, so they stay in contact.)
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material("friction = 0.5", 0.1);
    for (int k = 0; k < 4; ++k)
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"spherocylinder\"\ndiameter = 1e-3\nlength = 3e-3\nposition = " +
             vec(D, 0.3e-3 * k, 0.5e-3 + 1e-3 * k) + "\naxis = " + vec(D, 1.0, 0.0) +
             "\nvelocity = " + vec(D, k % 2 ? 0.05 : -0.05, 0) + "\n";  // sliding: the springs stretch
    t += floor_wall(D);
    auto held = [](const auto& s) {
        int n = 0;
        for (const auto& x : s.neighbors().pair_xi2) n += x.squaredNorm() != 0.0;
        return n;
    };
    auto a = make_solver<D>(t);
    int k = 0;
    for (; k < 20000 && held(a) == 0; ++k) a.step();
    BOOST_TEST_REQUIRE(held(a) > 0);
    RodSpec r;
    r.model = RodModel::spherocylinder;
    r.diameter = 1e-3, r.length = 3e-3;
    r.position = {0, 0, 0};
    r.position[D - 1] = 6e-3;
    r.axis = {1, 0, 0};
    a.add_body(r);
    for (int m = 0; m < 50; ++m) a.step();
    BOOST_TEST(held(a) > 0);
    BOOST_TEST(a.neighbors().extra_pairs.size() + a.neighbors().extra_walls.size() > 0);
    const std::string saved = a.save_state();
    for (int m = 0; m < 3000; ++m) a.step();
    auto b = make_solver<D>(t);
    b.load_state(saved);
    for (int m = 0; m < 3000; ++m) b.step();
    BOOST_TEST(a.save_state() == b.save_state());
    // Removing the poured capsule folds its extras into the lists and renumbers: every other
    // pair keeps both its springs.
    auto springs = [](const auto& s) {
        std::map<std::pair<int, int>, std::pair<typename Space<D>::Vec, typename Space<D>::Vec>> m;
        const auto& nl = s.neighbors();
        for (std::size_t e = 0; e < nl.pairs.size(); ++e) {
            const auto& p = nl.pairs[e];
            m[{s.bodies().id[p.bi], s.bodies().id[p.bj]}] = {p.xi, nl.pair_xi2.empty() ? typename Space<D>::Vec(
                                                                                           Space<D>::Vec::Zero())
                                                                                     : nl.pair_xi2[e]};
        }
        return m;
    };
    BOOST_TEST_REQUIRE(a.neighbors().extra_pairs.size() > 0);
    const auto before = springs(a);
    a.remove_bodies({a.bodies().n_bodies() - 1});
    BOOST_TEST(a.neighbors().extra_pairs.empty());
    const auto after = springs(a);
    int second = 0;
    for (const auto& [key, xs] : before) {
        if (key.first == 4 || key.second == 4) continue;  // the removed capsule's pairs
        BOOST_TEST_REQUIRE(after.count(key) == 1);
        BOOST_TEST((after.at(key).first == xs.first));
        BOOST_TEST((after.at(key).second == xs.second));
        second += xs.second.squaredNorm() != 0.0;
    }
    BOOST_TEST(second > 0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(add_and_remove_bodies, T, Dims) {
    constexpr int D = T::value;
    auto s = make_solver<D>(pile<D>());
    for (int k = 0; k < 500; ++k) s.step();
    RodSpec r;
    r.diameter = 1e-3, r.spheres = 3, r.spacing = 0.5e-3;
    r.position = {0, 0, 0};
    r.position[D - 1] = 8e-3;
    r.axis = {1, 0, 0};
    const int b = s.add_body(r);
    BOOST_TEST(s.bodies().id[b] == 4);
    BOOST_TEST(s.bodies().n_spheres() == 23);
    s.remove_bodies({0, 2});
    BOOST_TEST(s.bodies().n_bodies() == 3);
    BOOST_TEST(s.bodies().id[0] == 1);
    BOOST_TEST(s.bodies().id[2] == 4);
    BOOST_TEST(s.bodies().n_spheres() == 13);
    for (int k = 0; k < 2000; ++k) s.step();  // still consistent: no guard fires
    BOOST_TEST(s.bodies().x[2][D - 1] < 8e-3);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(guard_stops_runaway, T, Dims) {
    constexpr int D = T::value;
    auto s = make_solver<D>(pile<D>());
    s.speed_limit = 0.05;  // the rods reach this after ~5 ms of free fall
    BOOST_CHECK_EXCEPTION(
        for (int k = 0; k < 100000; ++k) s.step(), SimulationError, [](const SimulationError& e) {
            const std::string m = e.what();
            return m.find("body ") == 0 && m.find("step") != std::string::npos && m.find("exceeds") != std::string::npos;
        });
}

BOOST_AUTO_TEST_CASE_TEMPLATE(removed_wall_stops_acting, T, Dims) {
    constexpr int D = T::value;
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material() +
                    "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = " + vec(D, 0, 0.5e-3) +
                    "\n" + floor_wall(D);
    t.insert(t.rfind("normal"), "remove_at = 0.01\n");
    auto s = make_solver<D>(t);
    while (s.time() < 0.0099) s.step();
    BOOST_TEST(s.bodies().x[0][D - 1] > 0.49e-3);  // resting on the wall
    BOOST_TEST(s.n_active_contacts() == 1);
    while (s.time() < 0.02) s.step();
    BOOST_TEST(s.n_active_contacts() == 0);
    // Falls freely from rest from the moment the wall goes.
    const double fall = 0.5 * 9.81 * std::pow(s.time() - 0.01, 2);
    BOOST_TEST(s.bodies().x[0][D - 1] < 0.5e-3 - 0.9 * fall);
}

BOOST_AUTO_TEST_SUITE_END()
