// SPDX-License-Identifier: MIT
// The force pass's compiled paths (Solver::PassPath): blocks whose bodies and partners are single
// spheres take the spheres' path (no cores, no compound staging), and give the bits of the
// general path; a scene of rods and spheres runs both paths, block by block.
#include <omp.h>

#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
/// Spheres of two sizes packed loosely above a floor and thrown at each other (several touching
/// each sphere at once), listed first; with `rods`, a few rods of seven spheres beside them.
/// Friction and the damping mass `damping` (the default, "contact", stages every contact on the
/// general path for its compound).
template <int D>
Solver<D> heap(bool rods, const std::string& damping) {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81) + "\nsteps_per_contact = 25") +
                    material("friction = 0.5\ndamping_mass = \"" + damping + "\"", 0.3);
    for (int n = 0; n < 80; ++n) {
        const double d = n % 3 ? 1e-3 : 1.04e-3;
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = " + std::to_string(d) + "\nposition = " +
             vec(D, 1.06e-3 * (n % 8) + 0.3e-3 * (n / 8 % 2), 0.53e-3 + 1.06e-3 * (n / 8)) + "\nvelocity = " +
             vec(D, 0.4 * ((7 * n) % 5 - 2), 0.3 * ((3 * n) % 4 - 1.5)) + "\n";
    }
    if (rods)  // (few: the blocks are cut by load, and a rod's pairs weigh many spheres')
        for (int n = 0; n < 4; ++n)
            t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 7\nspacing = 0.5e-3\nposition = " +
                 vec(D, 14e-3 + 0.4e-3 * (n % 2), 0.6e-3 + 1.05e-3 * n) + "\naxis = " + vec(D, 1.0, 0.05 * (n % 3)) +
                 "\nvelocity = " + vec(D, 0.3 * (n % 2) - 0.15, 0.2 * (n % 3) - 0.2) + "\n";
    t += floor_wall(D);
    auto s = make_solver<D>(t);
    s.parallel_threshold = 0;  // the thread team even for this small heap
    s.block_contacts = 32;     // several blocks
    s.team.adaptive = false;
    return s;
}

template <int D>
std::string run_heap(bool rods, const std::string& damping, bool sphere_path, int threads,
                     typename Solver<D>::PassPath* path = nullptr) {
    auto s = heap<D>(rods, damping);
    s.sphere_path = sphere_path;
    omp_set_num_threads(threads);
    for (int k = 0; k < 3000; ++k) s.step();
    omp_set_num_threads(2);
    if (path) *path = s.pass_path();
    return s.save_state();
}
}  // namespace

BOOST_AUTO_TEST_SUITE(pass_path)

BOOST_AUTO_TEST_CASE_TEMPLATE(spheres_path_gives_the_general_paths_bits, T, Dims) {
    constexpr int D = T::value;
    for (const std::string damping : {"contact", "isolated", "body"}) {
        typename Solver<D>::PassPath on{}, off{};
        const std::string a = run_heap<D>(false, damping, true, 2, &on);
        const std::string b = run_heap<D>(false, damping, false, 1, &off);
        BOOST_TEST((a == b), damping);
        BOOST_TEST(on.blocks > 3);  // several blocks a pass
        BOOST_TEST(on.sphere_blocks == on.blocks);
        BOOST_TEST(off.sphere_blocks <= 1);  // (the constructor's first pass, before the switch)
        BOOST_TEST(on.damping_mass == damping);
        BOOST_TEST(on.friction);
        BOOST_TEST(on.walls);
        BOOST_TEST(!on.capsules);
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(spheres_and_rods_take_both_paths, T, Dims) {
    constexpr int D = T::value;
    typename Solver<D>::PassPath on{};
    const std::string a = run_heap<D>(true, "contact", true, 2, &on), b = run_heap<D>(true, "contact", false, 2);
    BOOST_TEST((a == b));
    BOOST_TEST(on.sphere_blocks > 0);
    BOOST_TEST(on.sphere_blocks < on.blocks);
    BOOST_TEST_MESSAGE("blocks " << on.blocks << ", on the spheres' path " << on.sphere_blocks);
}

// The blocks' paths are not saved: a restart finds them again from the loaded blocks.
BOOST_AUTO_TEST_CASE_TEMPLATE(a_restart_takes_the_same_paths, T, Dims) {
    constexpr int D = T::value;
    typename Solver<D>::PassPath straight{};
    const std::string whole = run_heap<D>(true, "contact", true, 2, &straight);
    auto first = heap<D>(true, "contact");
    for (int k = 0; k < 1500; ++k) first.step();
    auto second = heap<D>(true, "contact");
    second.load_state(first.save_state());
    const long blocks0 = second.pass_path().blocks, spheres0 = second.pass_path().sphere_blocks;
    for (int k = 0; k < 1500; ++k) second.step();
    BOOST_TEST((second.save_state() == whole));
    BOOST_TEST(second.pass_path().sphere_blocks - spheres0 > 0);
    BOOST_TEST(second.pass_path().sphere_blocks - spheres0 < second.pass_path().blocks - blocks0);
}

BOOST_AUTO_TEST_SUITE_END()
