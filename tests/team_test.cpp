// SPDX-License-Identifier: MIT
// The team size choice (rodem/team.hpp), fed with made-up window timings: it leaves a team that
// runs slower than fewer threads, tries the larger team less and less often while it keeps
// losing, returns when it wins again, skips the trials the machine's load says cannot win, and
// gives the caller's thread count back after each step.
#include <omp.h>

#include <boost/test/unit_test.hpp>
#include <vector>

#include "helpers.hpp"
#include "rodem/team.hpp"

using namespace rodem;

namespace {
/// Feeds windows of 100 steps at rate(team) steps/s until `windows` have passed; returns how
/// many of them ran with each team size (indexed by the size, 1 to max_threads).
template <class Rate>
std::vector<int> feed(TeamChoice& c, int windows, Rate rate) {
    std::vector<int> n(static_cast<std::size_t>(c.max_threads()) + 1, 0);
    for (int w = 0; w < windows; ++w) {
        ++n[c.team()];
        c.record(100, 100.0 / rate(c.team()));
    }
    return n;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(team)

BOOST_AUTO_TEST_CASE(a_slower_team_is_left_and_tried_less_often) {
    TeamChoice c(2);
    BOOST_TEST(c.team() == 2);
    // Busy machine: two threads run at a fifth of one thread's speed.
    auto n = feed(c, 1000, [](int t) { return t == 2 ? 200.0 : 1000.0; });
    BOOST_TEST(c.settled() == 1);
    // The first window at 2 threads (before the first trial), then trials that lose, ever
    // further apart (4, 16, 64, ... windows): few windows at the slow size.
    BOOST_TEST(n[2] <= 7);
    BOOST_TEST(n[1] + n[2] == 1000);
}

BOOST_AUTO_TEST_CASE(the_team_returns_when_it_wins_again) {
    TeamChoice c(2);
    feed(c, 300, [](int t) { return t == 2 ? 200.0 : 1000.0; });
    BOOST_TEST(c.settled() == 1);
    // The other process ends: two threads now run 1.9 times as fast as one. The next trial
    // (at most max_interval windows away) wins, and two threads stay.
    auto n = feed(c, TeamChoice::max_interval + 2, [](int t) { return t == 2 ? 1900.0 : 1000.0; });
    BOOST_TEST(c.settled() == 2);
    n = feed(c, 400, [](int t) { return t == 2 ? 1900.0 : 1000.0; });
    BOOST_TEST(c.settled() == 2);
    BOOST_TEST(n[1] <= 10);  // trials of one thread lose, ever further apart
}

BOOST_AUTO_TEST_CASE(a_small_gain_does_not_switch) {
    TeamChoice c(2);
    feed(c, 500, [](int t) { return t == 2 ? 1000.0 : 1050.0; });  // 5 %: below the margin
    BOOST_TEST(c.settled() == 2);
}

BOOST_AUTO_TEST_CASE(larger_teams_halve_and_double) {
    TeamChoice c(8);
    // Four threads are best (the machine has four free cores).
    feed(c, 2000, [](int t) { return t == 4 ? 4000.0 : t == 8 ? 1500.0 : 1000.0 * t; });
    BOOST_TEST(c.settled() == 4);
}

BOOST_AUTO_TEST_CASE(a_trial_far_behind_ends_early) {
    TeamChoice c(2);
    feed(c, 1, [](int) { return 1000.0; });  // the first window, settled at 2: 1000 steps/s
    BOOST_TEST(c.in_trial());
    BOOST_TEST(c.team() == 1);
    const double w = 0.025;
    BOOST_TEST(!c.lost_early(1, 0.001, w));  // too early to tell
    BOOST_TEST(!c.lost_early(5, 0.006, w));  // 833 steps/s: could still win
    BOOST_TEST(c.lost_early(4, 0.006, w));   // 667 steps/s: behind
    c.record(2, 0.006);
    BOOST_TEST(!c.in_trial());
    BOOST_TEST(c.settled() == 2);
    BOOST_TEST(!c.lost_early(2, 0.006, w));  // not in a trial
}

BOOST_AUTO_TEST_CASE(trials_that_cannot_win_are_skipped) {
    // Busy machine, and no idle core: after the first trial (one thread, which wins) no window
    // runs at two threads again, though each interval looks.
    TeamChoice c(2);
    const MachineLoad busy{0.0, 0.6};
    for (int w = 0; w < 1000; ++w) c.record(100, c.team() == 2 ? 0.5 : 0.1, busy);
    BOOST_TEST(c.settled() == 1);
    BOOST_TEST(c.steps_by_team()[2] == 100);  // (the first window only)
    BOOST_TEST(c.trials() == 1);
    BOOST_TEST(c.trials_kept() == 1);
    BOOST_TEST(c.trials_skipped() > 1000 / TeamChoice::max_skip_interval - 2);
    // A core comes free: the next look tries two threads, which now win.
    const MachineLoad freed{1.0, 0.6};
    for (int w = 0; w < TeamChoice::max_skip_interval + 2; ++w) c.record(100, c.team() == 2 ? 0.055 : 0.1, freed);
    BOOST_TEST(c.settled() == 2);
}

BOOST_AUTO_TEST_CASE(a_busy_start_runs_no_larger_team) {
    // Started with one thread (another process held the other core): while no core is idle,
    // no window runs at two.
    TeamChoice c(2);
    c.reset(2, 1);
    BOOST_TEST(c.team() == 1);
    for (int w = 0; w < 500; ++w) c.record(100, c.team() == 2 ? 0.5 : 0.1, MachineLoad{0.0, 1.0});
    BOOST_TEST(c.steps_by_team()[2] == 0);
    BOOST_TEST(c.trials() == 0);
}

BOOST_AUTO_TEST_CASE(a_team_with_its_cores_to_itself_is_not_shrunk) {
    // Idle machine: two threads had their cores (CPU time = 2 x wall). The first trial of one
    // thread runs and loses; later ones are skipped, so no window runs at one thread again.
    TeamChoice c(2);
    const MachineLoad own{-1.0, 1.0};
    for (int w = 0; w < 1000; ++w) c.record(100, c.team() == 2 ? 0.055 : 0.1, own);
    BOOST_TEST(c.settled() == 2);
    BOOST_TEST(c.steps_by_team()[1] == 100);
    BOOST_TEST(c.trials() == 1);
    // Another process takes a core: the team gets 60 % of its cores, and one thread is tried.
    const MachineLoad shared{-1.0, 0.6};
    for (int w = 0; w < 10; ++w) c.record(100, c.team() == 2 ? 0.2 : 0.1, shared);
    BOOST_TEST(c.settled() == 1);
}

BOOST_AUTO_TEST_CASE(one_thread_never_changes) {
    TeamChoice c(1);
    auto n = feed(c, 100, [](int) { return 1000.0; });
    BOOST_TEST(n[1] == 100);
    BOOST_TEST(c.team() == 1);
}

BOOST_AUTO_TEST_CASE(a_step_gives_the_callers_thread_count_back) {
    TeamGovernor g;
    omp_set_num_threads(2);
    {
        const TeamGovernor::Step s(g);
        BOOST_TEST(omp_get_max_threads() == g.choice().team());
    }
    BOOST_TEST(omp_get_max_threads() == 2);
    BOOST_TEST(g.choice().max_threads() == 2);
    omp_set_num_threads(3);  // the caller changes its count: the governor starts afresh with it
    { const TeamGovernor::Step s(g); }
    BOOST_TEST(g.choice().max_threads() == 3);
    BOOST_TEST(omp_get_max_threads() == 3);
    omp_set_num_threads(2);
}

BOOST_AUTO_TEST_SUITE_END()
