// SPDX-License-Identifier: MIT
// Determinism: the same scene gives bit-identical states run to run and with 1 or 2 threads
// (contact forces are summed per body in an order fixed by the blocks, see neighbor_list.hpp);
// renumbering the bodies in cell order changes only round-off.
#include <omp.h>

#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
template <int D>
Solver<D> pile() {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material("friction = 0.5");
    for (int n = 0; n < 40; ++n) {
        const int k = (17 * n) % 40;  // listed out of spatial order, so renumbering moves them
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 7\nspacing = 0.5e-3\nposition = " +
             vec(D, 4.2e-3 * (k % 5) + 0.3e-3 * (k / 5), 1e-3 + 1.5e-3 * (k / 5)) + "\naxis = " + vec(D, 1.0, 0.03 * (k % 3) - 0.03) + "\n";
    }
    t += floor_wall(D);
    return make_solver<D>(t);
}

template <int D>
std::string run_pile(int threads) {
    auto s = pile<D>();
    s.parallel_threshold = 0;  // use the thread team even for this small pile
    s.block_contacts = 64;     // and several blocks, some pairs crossing between them
    s.sort_threshold = 0;      // renumbered in cell order too
    s.sort_every = 3;
    omp_set_num_threads(threads);
    for (int k = 0; k < 1500; ++k) s.step();
    omp_set_num_threads(2);
    return s.save_state();
}
}  // namespace

BOOST_AUTO_TEST_SUITE(determinism)

BOOST_AUTO_TEST_CASE_TEMPLATE(one_and_two_threads_agree_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    const std::string one = run_pile<D>(1), two = run_pile<D>(2), again = run_pile<D>(2);
    BOOST_TEST(one.size() == two.size());
    BOOST_TEST((one == two));
    BOOST_TEST((two == again));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(renumbering_changes_only_round_off, T, Dims) {
    constexpr int D = T::value;
    auto plain = pile<D>(), sorted = pile<D>();
    plain.sort_threshold = 1L << 40;  // never renumbered
    sorted.sort_threshold = 0;
    sorted.sort_every = 1;  // at every rebuild
    const long builds0 = sorted.neighbors().n_builds;
    for (int k = 0; k < 40000 && sorted.neighbors().n_builds < builds0 + 1; ++k) plain.step(), sorted.step();
    BOOST_TEST(sorted.neighbors().n_builds >= builds0 + 1);
    const auto& a = plain.bodies();
    const auto& b = sorted.bodies();
    bool renumbered = false;
    for (int i = 0; i < a.n_bodies(); ++i) renumbered = renumbered || a.id[i] != b.id[i];
    BOOST_TEST(renumbered);
    const auto ia = a.by_id(), ib = b.by_id();
    double dx = 0.0, dv = 0.0, v = 0.0;
    for (std::size_t k = 0; k < ia.size(); ++k) {
        BOOST_TEST(a.id[ia[k]] == b.id[ib[k]]);
        dx = std::max(dx, (a.x[ia[k]] - b.x[ib[k]]).norm());
        dv = std::max(dv, (a.v[ia[k]] - b.v[ib[k]]).norm());
        v = std::max(v, a.v[ia[k]].norm());
    }
    BOOST_TEST(dx < 1e-10);  // [m], rods of 1 mm: round-off grown over the run, not a force error
    BOOST_TEST(dv < 1e-6 * std::max(v, 1e-3));
}

BOOST_AUTO_TEST_SUITE_END()
