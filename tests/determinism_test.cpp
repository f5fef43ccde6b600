// SPDX-License-Identifier: MIT
// Determinism: the same scene gives bit-identical states run to run and with 1 or 2 threads
// (contact forces are summed per body in an order fixed by the blocks, see neighbor_list.hpp);
// renumbering the bodies in cell order changes only round-off. The team may change size from
// step to step (the governor on a busy machine) without changing a bit. Both for rods of spheres and for
// spherocylinders, whose parallel contacts hold a second spring (NeighborList::pair_xi2, which
// must follow its pair through the renumbering).
#include <omp.h>

#include <boost/test/data/test_case.hpp>
#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
/// Spherocylinders in rows lying on each other, each sliding along its axis against the rows
/// next to it: parallel contacts at two points, both springs stretched. Damped (e = 0.1), so
/// the rows stay in contact.
template <int D>
Solver<D> capsule_pile() {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81) + "\nsteps_per_contact = 25") + material("friction = 0.5", 0.1);
    for (int n = 0; n < 40; ++n) {
        const int k = (17 * n) % 40;  // listed out of spatial order, so renumbering moves them
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"spherocylinder\"\ndiameter = 1e-3\nlength = 3e-3\nposition = " +
             vec(D, 4.2e-3 * (k % 5) + 0.3e-3 * (k / 5), 0.5e-3 + 1e-3 * (k / 5)) + "\naxis = " + vec(D, 1.0, 0.0) +
             "\nvelocity = " + vec(D, (k / 5) % 2 ? 0.05 : -0.05, 0) + "\n";
    }
    t += floor_wall(D);
    return make_solver<D>(t);
}

template <int D>
Solver<D> pile(bool capsules = false) {
    if (capsules) return capsule_pile<D>();
    // (25 steps per contact: the piles test the lists and sums, and need rebuilds within their steps)
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81) + "\nsteps_per_contact = 25") + material("friction = 0.5");
    for (int n = 0; n < 40; ++n) {
        const int k = (17 * n) % 40;  // listed out of spatial order, so renumbering moves them
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 7\nspacing = 0.5e-3\nposition = " +
             vec(D, 4.2e-3 * (k % 5) + 0.3e-3 * (k / 5), 1e-3 + 1.5e-3 * (k / 5)) + "\naxis = " + vec(D, 1.0, 0.03 * (k % 3) - 0.03) + "\n";
    }
    t += floor_wall(D);
    return make_solver<D>(t);
}

/// Pairs holding a non-zero second spring now.
template <int D>
int second_springs(const Solver<D>& s) {
    int n = 0;
    for (const auto& x : s.neighbors().pair_xi2) n += x.squaredNorm() != 0.0;
    return n;
}

/// threads = 0: the team changes between 1 and 2 threads every few steps, as the governor
/// changes it on a busy machine (rodem/team.hpp).
template <int D>
std::string run_pile(int threads, bool capsules = false, int* held = nullptr) {
    auto s = pile<D>(capsules);
    s.parallel_threshold = 0;  // use the thread team even for this small pile
    s.block_contacts = 64;     // and several blocks, some pairs crossing between them
    s.sort_threshold = 0;      // renumbered in cell order too
    s.sort_every = 3;
    s.team.adaptive = false;   // exactly the threads asked for
    omp_set_num_threads(std::max(threads, 1));
    int most = 0;
    for (int k = 0; k < 1500; ++k) {
        if (threads == 0) omp_set_num_threads(k % 7 < 3 ? 2 : 1);
        s.step(), most = std::max(most, second_springs(s));
    }
    if (held) *held = most;
    omp_set_num_threads(2);
    return s.save_state();
}
/// Renumbering at every rebuild against never: the same motion up to round-off.
template <int D>
void renumbering_check(bool capsules) {
    auto plain = pile<D>(capsules), sorted = pile<D>(capsules);
    plain.sort_threshold = 1L << 40;  // never renumbered
    sorted.sort_threshold = 0;
    sorted.sort_every = 1;  // at every rebuild
    const long builds0 = sorted.neighbors().n_builds;
    // Capsules: until a renumbering found second springs to carry.
    int carried = 0;
    for (int k = 0; k < 40000 && (sorted.neighbors().n_builds < builds0 + 1 || (capsules && carried == 0)); ++k) {
        const long builds = sorted.neighbors().n_builds;
        const int held = second_springs(sorted);
        plain.step(), sorted.step();
        if (sorted.neighbors().n_builds > builds) carried = std::max(carried, held);
    }
    BOOST_TEST(sorted.neighbors().n_builds >= builds0 + 1);
    if (capsules) BOOST_TEST(carried > 0);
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
}  // namespace

BOOST_AUTO_TEST_SUITE(determinism)

BOOST_AUTO_TEST_CASE_TEMPLATE(one_and_two_threads_agree_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    const std::string one = run_pile<D>(1), two = run_pile<D>(2), again = run_pile<D>(2);
    BOOST_TEST(one.size() == two.size());
    BOOST_TEST((one == two));
    BOOST_TEST((two == again));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(a_team_changing_size_agrees_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    BOOST_TEST((run_pile<D>(1) == run_pile<D>(0)));
    BOOST_TEST((run_pile<D>(1, true) == run_pile<D>(0, true)));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(capsules_one_and_two_threads_agree_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    int held = 0;
    const std::string one = run_pile<D>(1, true, &held), two = run_pile<D>(2, true);
    BOOST_TEST(held > 0);  // second springs were in play
    BOOST_TEST((one == two));
}

// Cutting the bodies into blocks (pairs between blocks leave a share in a boundary slot, zeroed
// by the pass that reads it) against one block: the same motion up to round-off (the sums run in
// another order). A slot that kept a share from an earlier pass would push bodies apart.
BOOST_AUTO_TEST_CASE_TEMPLATE(blocks_change_only_round_off, T, Dims) {
    constexpr int D = T::value;
    auto one = capsule_pile<D>(), blocked = capsule_pile<D>();  // (in contact from the start)
    for (auto* s : {&one, &blocked}) s->sort_threshold = 1L << 40;
    one.block_contacts = 1L << 40;
    blocked.block_contacts = 8;  // (the pile lists some 60 contacts)
    blocked.parallel_threshold = 0;
    // (The blocks are cut at a rebuild: the first one after the constructor's.)
    std::size_t slots = 0;
    const long builds0 = blocked.neighbors().n_builds;
    for (int k = 0, after = 0; k < 60000 && after < 2000; ++k) {
        one.step(), blocked.step();
        slots = std::max(slots, blocked.neighbors().slot_body.size());
        after += blocked.neighbors().n_builds > builds0;
    }
    BOOST_TEST(one.neighbors().n_blocks() == 1);
    BOOST_TEST(blocked.neighbors().n_blocks() > 2);
    BOOST_TEST(slots > 0);
    BOOST_TEST(blocked.n_active_contacts() > 20);
    const auto& a = one.bodies();
    const auto& b = blocked.bodies();
    double dx = 0.0, dv = 0.0, v = 0.0;
    for (int i = 0; i < a.n_bodies(); ++i) {
        dx = std::max(dx, (a.x[i] - b.x[i]).norm());
        dv = std::max(dv, (a.v[i] - b.v[i]).norm());
        v = std::max(v, a.v[i].norm());
    }
    BOOST_TEST(dx < 1e-10);
    BOOST_TEST(dv < 1e-6 * std::max(v, 1e-3));
}

BOOST_DATA_TEST_CASE(renumbering_changes_only_round_off_2d, boost::unit_test::data::make({false, true}), capsules) {
    renumbering_check<2>(capsules);
}
BOOST_DATA_TEST_CASE(renumbering_changes_only_round_off_3d, boost::unit_test::data::make({false, true}), capsules) {
    renumbering_check<3>(capsules);
}

BOOST_AUTO_TEST_SUITE_END()
