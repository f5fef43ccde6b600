// SPDX-License-Identifier: MIT
// The size of the thread team, chosen from the measured speed of the steps. A step joins its
// threads at barriers, so on a shared machine a team waits for whichever thread the OS has
// descheduled: two threads beside a competing process can run several times slower than one.
// The team therefore times windows of steps, now and then tries a window with another team
// size (half or double), keeps that size when it ran faster, and tries less often each time a
// trial loses; a trial that runs clearly slower ends its window early. The first
// window runs on the cores no other runnable thread holds at the start. A trial that cannot
// win is skipped, and looked at again soon: a larger team while the machine has no idle core for
// it, and, after the first trial, a smaller one while the team had its cores to itself (its CPU
// time kept up with the wall clock). Results do not depend on the team size (the force sums
// are fixed by blocks, not threads), so the choice moves only the wall time.
#pragma once
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rodem {

/// What a window saw of the machine, to skip trials that cannot win; negative: not known.
struct MachineLoad {
    double idle_cores = -1.0;  ///< cores idle on average since the last decision
    double own_share = -1.0;   ///< the process's CPU time / (wall time x team) in the window
};

/// The decision alone: fed with measured windows, it names the team for the next one.
class TeamChoice {
  public:
    /// A trial must beat the settled team by this factor to replace it (noise margin).
    static constexpr double gain = 1.1;
    /// Windows between trials: at first (the first trial follows the first window: the machine's
    /// state is barely known at the start), and at most (four times longer after each lost trial, so
    /// that lost trials cost little even when the trial team is many times slower).
    static constexpr int first_interval = 1, backoff = 4, max_interval = 1024;
    /// Windows between looks while trials are skipped, at most.
    static constexpr int max_skip_interval = 16;
    /// A larger team is tried only with this many idle cores per added thread; a smaller one
    /// only when the team got less than this share of its cores.
    static constexpr double idle_per_thread = 0.5, full_share = 0.95;
    /// A trial's rate, as a fraction of the settled one, below which it ends after a fifth of a window.
    static constexpr double early_loss = 0.8;

    explicit TeamChoice(int max_threads = 1) { reset(max_threads); }
    /// Starts afresh with at most max_threads, the first window with `start` of them (0: all).
    void reset(int max_threads, int start = 0) {
        max_ = std::max(1, max_threads);
        team_ = settled_ = start > 0 ? std::min(start, max_) : max_;
        interval_ = wait_ = first_interval;
        rate_ = 0.0;
        trial_ = false;
        up_ = false;
        steps_by_team_.assign(max_ + 1, 0);
        seconds_by_team_.assign(max_ + 1, 0.0);
        trials_ = kept_ = skipped_ = 0;
    }
    /// What the windows recorded: steps and seconds [s] run by each team size (index = threads),
    /// trials run, trials kept, and trials skipped as unable to win.
    const std::vector<long>& steps_by_team() const { return steps_by_team_; }
    const std::vector<double>& seconds_by_team() const { return seconds_by_team_; }
    long trials() const { return trials_; }
    long trials_kept() const { return kept_; }
    long trials_skipped() const { return skipped_; }
    int max_threads() const { return max_; }
    /// Threads for the next window.
    int team() const { return team_; }
    /// The team size kept between trials.
    int settled() const { return settled_; }
    bool in_trial() const { return trial_; }
    /// Whether the next record() may start (or skip) a trial: the only windows whose load matters.
    bool deciding_next() const { return !trial_ && wait_ <= 1; }
    /// Whether a trial window already lost after `steps` steps in `seconds`: it has run for a
    /// fifth of a window at less than early_loss times the settled team's rate, and would need
    /// the rest of it at over 1.17 times to win (a losing trial, one thread on an idle machine or
    /// two beside a competing process, then costs a fifth of a window).
    bool lost_early(long steps, double seconds, double window_seconds) const {
        return trial_ && seconds >= 0.2 * window_seconds && static_cast<double>(steps) < early_loss * rate_ * seconds;
    }

    /// A window of `steps` steps with team() threads took `seconds`, under `load`.
    void record(long steps, double seconds, const MachineLoad& load = {}) {
        if (max_ == 1 || steps <= 0 || !(seconds > 0.0)) return;
        const double rate = static_cast<double>(steps) / seconds;
        steps_by_team_[team_] += steps;
        seconds_by_team_[team_] += seconds;
        if (trial_) {
            trial_ = false;
            ++trials_;
            if (rate > gain * rate_) {
                settled_ = team_, interval_ = first_interval, rate_ = rate, ++kept_;
            } else {
                lose();
            }
            wait_ = interval_;
            return;
        }
        rate_ = rate;
        if (--wait_ > 0) return;
        const int next = trial_size();
        if (cannot_win(next, load)) {
            // Skipping costs no window: look again soon (the interval doubles up to
            // max_skip_interval windows), so that a change of the machine is seen.
            ++skipped_;
            if (interval_ < max_skip_interval) interval_ = std::min(2 * interval_, max_skip_interval);
            wait_ = interval_;
            return;
        }
        trial_ = true;
        team_ = next;
    }

  private:
    void lose() { team_ = settled_, interval_ = std::min(backoff * interval_, max_interval); }
    /// A larger team needs idle cores; a smaller one can win only if the team was descheduled
    /// (or, as the first trial tests, the work does not scale).
    bool cannot_win(int next, const MachineLoad& load) const {
        if (next > settled_) return load.idle_cores >= 0.0 && load.idle_cores < idle_per_thread * (next - settled_);
        return trials_ > 0 && load.own_share >= full_share;
    }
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
    std::vector<long> steps_by_team_;
    std::vector<double> seconds_by_team_;
    long trials_ = 0, kept_ = 0, skipped_ = 0;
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
            online_cores_ = static_cast<double>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
            choice_.reset(caller_, adaptive ? free_cores() : 0);
            window_steps_ = 0;
            start_ = Clock::now();
            cpu_start_ = process_cpu_seconds();
            mark_idle();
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
        const long decisions = choice_.trials() + choice_.trials_skipped();
        const double cpu = process_cpu_seconds();
        MachineLoad load;
        if (cpu_start_ >= 0.0 && cpu >= 0.0) load.own_share = (cpu - cpu_start_) / (s * team_);
        if (choice_.settled() < caller_ && choice_.deciding_next()) load.idle_cores = idle_cores_since_mark();
        choice_.record(window_steps_, s, load);
        // Idle cores are counted from one decision (a trial, or a skipped one) to the next.
        if (choice_.in_trial() || choice_.trials() + choice_.trials_skipped() != decisions) mark_idle();
        window_steps_ = 0;
        start_ = t;
        cpu_start_ = cpu;
    }

    static double process_cpu_seconds() {
        timespec ts{};
        if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return -1.0;
        return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
    /// The start of a /proc file (read into `buf`, no allocation: this runs in the time loop);
    /// false where it cannot be read.
    template <std::size_t N>
    static bool read_proc(const char* path, char (&buf)[N]) {
        const int fd = ::open(path, O_RDONLY);
        if (fd < 0) return false;
        const ssize_t n = ::read(fd, buf, N - 1);
        ::close(fd);
        if (n <= 0) return false;
        buf[n] = '\0';
        return true;
    }
    /// The machine's idle and busy time so far, in clock ticks of all cores (Linux /proc/stat:
    /// user nice system idle iowait irq softirq steal); false where it cannot be read.
    static bool cpu_ticks(double& idle, double& total) {
        char buf[512];
        if (!read_proc("/proc/stat", buf) || std::strncmp(buf, "cpu ", 4) != 0) return false;
        idle = total = 0.0;
        char* p = buf + 4;
        for (int k = 0; k < 8; ++k) {
            char* end = nullptr;
            const double v = std::strtod(p, &end);
            if (end == p) break;
            total += v;
            if (k == 3 || k == 4) idle += v;
            p = end;
        }
        return total > 0.0;
    }
    /// Cores not taken by other runnable threads now (/proc/loadavg's fourth field counts the
    /// runnable ones, this thread included), at least 1; 0 where it cannot be read.
    int free_cores() const {
        char buf[256];
        if (!read_proc("/proc/loadavg", buf)) return 0;
        char* p = buf;
        for (int k = 0; k < 3; ++k) std::strtod(p, &p);
        const long running = std::strtol(p, nullptr, 10);
        if (running < 1) return 0;
        return std::max(1, static_cast<int>(online_cores_) - static_cast<int>(running - 1));
    }
    void mark_idle() { marked_ = cpu_ticks(idle_mark_, total_mark_); }
    /// Cores idle on average since the mark, or -1.
    double idle_cores_since_mark() const {
        double idle, total;
        if (!marked_ || !cpu_ticks(idle, total) || total <= total_mark_) return -1.0;
        return (idle - idle_mark_) / (total - total_mark_) * online_cores_;
    }

    TeamChoice choice_;
    bool started_ = false;
    int caller_ = 1, team_ = 1;  ///< the caller's thread count, and the team of this step
    long window_steps_ = 0;
    Clock::time_point start_{};
    double cpu_start_ = -1.0;  ///< the process's CPU time at the window's start [s]
    bool marked_ = false;
    double idle_mark_ = 0.0, total_mark_ = 0.0;  ///< /proc/stat ticks at the last decision
    double online_cores_ = 1.0;
};

}  // namespace rodem
