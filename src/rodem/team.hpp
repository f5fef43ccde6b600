// SPDX-License-Identifier: MIT
// The size of the thread team, chosen from the measured speed of the steps. A step joins its
// threads at barriers, so on a shared machine a team waits for whichever thread the OS has
// descheduled: two threads beside a competing process can run several times slower than one.
// The team therefore times windows of steps, now and then tries a window with another team
// size (half or double), keeps that size when it ran faster, and tries less often each time a
// trial loses; a trial that runs at less than half the speed ends its window early. Results do
// not depend on the team size (the force sums are fixed by blocks, not threads), so the choice
// moves only the wall time.
#pragma once
#include <algorithm>
#include <chrono>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rodem {

/// The decision alone: fed with measured windows, it names the team for the next one.
class TeamChoice {
  public:
    /// A trial must beat the settled team by this factor to replace it (noise margin).
    static constexpr double gain = 1.1;
    /// Windows between trials: at first (the first trial follows the first window: the machine's
    /// state is unknown at the start), and at most (four times longer after each lost trial, so
    /// that lost trials cost little even when the trial team is many times slower).
    static constexpr int first_interval = 1, backoff = 4, max_interval = 1024;

    explicit TeamChoice(int max_threads = 1) { reset(max_threads); }
    void reset(int max_threads) {
        max_ = std::max(1, max_threads);
        team_ = settled_ = max_;
        interval_ = wait_ = first_interval;
        rate_ = 0.0;
        trial_ = false;
        up_ = false;
    }
    int max_threads() const { return max_; }
    /// Threads for the next window.
    int team() const { return team_; }
    /// The team size kept between trials.
    int settled() const { return settled_; }
    bool in_trial() const { return trial_; }
    /// Whether a trial window already lost by far after `steps` steps in `seconds`: it has run
    /// for a fifth of a window at less than half the settled team's rate (on a busy machine a
    /// trial team can be several times slower: its window then ends early, and costs less).
    bool lost_early(long steps, double seconds, double window_seconds) const {
        return trial_ && seconds >= 0.2 * window_seconds && static_cast<double>(steps) < 0.5 * rate_ * seconds;
    }

    /// A window of `steps` steps with team() threads took `seconds`.
    void record(long steps, double seconds) {
        if (max_ == 1 || steps <= 0 || !(seconds > 0.0)) return;
        const double rate = static_cast<double>(steps) / seconds;
        if (trial_) {
            trial_ = false;
            if (rate > gain * rate_) {
                settled_ = team_, interval_ = first_interval, rate_ = rate;
            } else {
                team_ = settled_, interval_ = std::min(backoff * interval_, max_interval);
            }
            wait_ = interval_;
            return;
        }
        rate_ = rate;
        if (--wait_ > 0) return;
        trial_ = true;
        team_ = trial_size();
    }

  private:
    /// Half or double the settled team, alternating where both exist.
    int trial_size() {
        if (settled_ == 1) return std::min(max_, 2);
        if (settled_ == max_) return std::max(1, max_ / 2);
        up_ = !up_;
        return up_ ? std::min(max_, 2 * settled_) : std::max(1, settled_ / 2);
    }

    int max_ = 1, team_ = 1, settled_ = 1;
    int interval_ = first_interval, wait_ = first_interval;
    double rate_ = 0.0;  ///< steps per second of the settled team, last window
    bool trial_ = false, up_ = false;
};

/// TeamChoice on the clock and on OpenMP. A Step lives for one solver step: it gives OpenMP
/// the chosen team for the step's parallel regions and restores the caller's thread count
/// afterwards, so that outside a step the count is always the caller's (--threads,
/// OMP_NUM_THREADS or omp_set_num_threads), and solvers stepped in turn do not disturb each
/// other. The caller's count is the most the team may have; a change of it starts afresh.
class TeamGovernor {
  public:
    using Clock = std::chrono::steady_clock;
    /// Shortest window [s]: several scheduler time slices, so that one lost slice is averaged.
    static constexpr double window_seconds = 0.025;
    /// What new governors start with (the command line's --fixed-threads clears it).
    static inline bool adaptive_by_default = true;
    /// Off: the team is always the caller's thread count.
    bool adaptive = adaptive_by_default;

    class Step {
      public:
        explicit Step(TeamGovernor& g) : g_(g) { g_.begin_step(); }
        ~Step() { g_.end_step(); }
        Step(const Step&) = delete;
        Step& operator=(const Step&) = delete;

      private:
        TeamGovernor& g_;
    };

    const TeamChoice& choice() const { return choice_; }

  private:
    void begin_step() {
#ifdef _OPENMP
        caller_ = omp_get_max_threads();
        if (caller_ != choice_.max_threads() || !started_) {
            choice_.reset(caller_);
            window_steps_ = 0;
            start_ = Clock::now();
            started_ = true;
        }
        team_ = adaptive ? choice_.team() : caller_;
        if (team_ != caller_) omp_set_num_threads(team_);
#endif
    }
    void end_step() {
#ifdef _OPENMP
        if (team_ != caller_) omp_set_num_threads(caller_);
#endif
        if (!adaptive || caller_ == 1) return;
        ++window_steps_;
        const auto t = Clock::now();
        const double s = std::chrono::duration<double>(t - start_).count();
        if (s < window_seconds && !choice_.lost_early(window_steps_, s, window_seconds)) return;
        choice_.record(window_steps_, s);
        window_steps_ = 0;
        start_ = t;
    }

    TeamChoice choice_;
    bool started_ = false;
    int caller_ = 1, team_ = 1;  ///< the caller's thread count, and the team of this step
    long window_steps_ = 0;
    Clock::time_point start_{};
};

}  // namespace rodem
