// SPDX-License-Identifier: MIT
// Determinism: the same scene gives bit-identical states run to run and with 1 or 2 threads
// (contact forces are summed per body in a fixed order, see Solver::contact_pass).
#include <omp.h>

#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
template <int D>
std::string run_pile(int threads) {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material("friction = 0.5");
    for (int k = 0; k < 40; ++k)
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 7\nspacing = 0.5e-3\nposition = " +
             vec(D, 4.2e-3 * (k % 5) + 0.3e-3 * (k / 5), 1e-3 + 1.5e-3 * (k / 5)) + "\naxis = " + vec(D, 1.0, 0.03 * (k % 3) - 0.03) + "\n";
    t += floor_wall(D);
    auto s = make_solver<D>(t);
    s.parallel_threshold = 0;  // use the thread team even for this small pile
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

BOOST_AUTO_TEST_SUITE_END()
