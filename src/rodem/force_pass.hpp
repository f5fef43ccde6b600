// SPDX-License-Identifier: MIT
// ForcePass<Dim>: what a contact force pass keeps between its blocks and between passes: the
// boundary slots, the per-thread staging of contacts, the per-block guards and optional outputs
// (stress moments, contact list), the order in which threads take the blocks, and the merge of
// the blocks' results in block order. The loop over the contacts is contact_sweep.hpp; the
// force of one contact is the kernel (contact/kernel.hpp).
//
// Blocks (see neighbor_list.hpp): the bodies are cut into ranges holding about equal numbers of
// contacts. A block adds its contacts' forces straight into its own bodies and leaves a later
// block's share in a slot, which that block adds after its own contacts. The sums are exact
// (exact_sum.hpp), so a body's force does not depend on the order its contacts come in: not on
// the blocks, the threads, nor on how the bodies are shared out between processes.
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "rodem/contact/compound.hpp"
#include "rodem/contact/kernel.hpp"
#include "rodem/exact_sum.hpp"
#include "rodem/neighbor/neighbor_list.hpp"

namespace rodem {

/// One contact of a recorded force pass (Solver::record_contacts): the two bodies by id and
/// their spheres touching, each by its index within its body (body_j = -1: a wall, whose index
/// sphere_j then holds), the contact point, the unit normal (from the first body into the
/// second), the overlap [m] (negative within a contact's time window, see docs/model.md) and the
/// contact's force on the second body [N] in its normal and tangential parts (the first body gets
/// the opposite). By id, a record outlives the bodies' renumbering and removal after its pass.
template <int Dim>
struct ContactRecord {
    using Vec = typename Space<Dim>::Vec;
    int body_i, body_j, sphere_i, sphere_j;
    double overlap;
    Vec point, normal, normal_force, tangential_force;
};

namespace detail {
inline int thread_index() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}
/// Threads in the running team (1 outside a parallel region).
inline int team_threads() {
#ifdef _OPENMP
    return omp_get_num_threads();
#else
    return 1;
#endif
}
inline int max_threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
}

/// Called by both threads of a team of two: runs f(i) once for every i in [0, n), the first
/// thread from 0 up, the second from n - 1 down, until they meet, so that each keeps a
/// contiguous run and where they meet follows the work actually done (two cores of a shared
/// machine do not run equally fast: the same static share can take one thread 30 % longer).
/// `taken` is shared and 0 at the start. No barrier. Returns false, doing nothing, in a team
/// of another size.
template <class F>
bool two_ended(int n, int& taken, F&& f) {
#ifdef _OPENMP
    if (omp_get_num_threads() != 2) return false;
    const bool first = omp_get_thread_num() == 0;
    for (int next = first ? 0 : n - 1;; next += first ? 1 : -1) {
        int t;
#pragma omp atomic capture
        t = taken++;
        if (t >= n) break;
        f(next);
    }
    return true;
#else
    (void)n, (void)taken, (void)f;
    return false;
#endif
}

#ifdef RODEM_PASS_CYCLES
/// Measurement build only (cmake -DRODEM_PASS_CYCLES=ON, one thread): time-stamp counts of the
/// force blocks' three parts, printed at exit, for the cycles per pair and per candidate quoted
/// in bench/README.md (the hopper sizes).
struct PassCycles {
    double sweep = 0, contacts = 0, walls = 0, pairs = 0, candidates = 0;
    void add(double s, double c, double w, double p, double n) {
        sweep += s, contacts += c, walls += w, pairs += p, candidates += n;
    }
    ~PassCycles() {
        std::fprintf(stderr, "PASS_CYCLES sweep=%.3g contacts=%.3g walls=%.3g pairs=%.3g candidates=%.3g "
                     "per_pair=%.1f per_candidate=%.1f\n", sweep, contacts, walls, pairs, candidates,
                     sweep / std::max(pairs, 1.0), contacts / std::max(candidates, 1.0));
    }
};
inline PassCycles pass_cycles;
#endif
}  // namespace detail

template <int Dim>
class ForcePass {
  public:
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using AngVel = typename S::AngVel;
    using VirialMat = Eigen::Matrix<double, Dim, Dim>;

    /// A body's contact force [N] and torque [N m] summed exactly (exact_sum.hpp); also a pair's
    /// share for a second body in another block (a slot).
    struct Slot {
        ExactSum<Vec> f;
        ExactSum<AngVel> tq;
        static Slot zero() { return {ExactSum<Vec>::zero(), ExactSum<AngVel>::zero()}; }
    };
    using BodySum = Slot;
    /// Largest overlap (as a fraction of the smaller diameter, and its body) and pushing contacts.
    /// Ties go to the lower body index, so the body named does not depend on the order either.
    struct Guard {
        double ratio = 0.0;
        int body = -1;
        int active = 0;
        [[gnu::always_inline]] void take(double r, int b) {
            if (r > ratio || (r == ratio && r > 0.0 && b < body)) ratio = r, body = b;
        }
        void take(const Guard& g) { take(g.ratio, g.body); }
    };
    /// A contact staged until its body's other contacts are known: its geometry, its stiffness
    /// weight in a compound contact [N/m], and where its spring and force go.
    struct Touch {
        ContactGeometry<Dim> g;
        double weight;
        int bi, bj, pair, group;
        int si, sj;  ///< the spheres (sj: the wall's index when bj = -1)
        std::uint64_t key;  ///< its compound: (first body, second body and image) or (body, floor)
        Vec* xi;
        Slot* slot;
    };
    /// Per thread: the staged contacts of the running body and their compound contacts.
    struct Staging {
        std::vector<Touch> touches;
        std::vector<Compound<Dim>> groups;
    };

    /// Sets a pass up from the lists (one thread): zeroed slots for new lists, per-block guards
    /// and outputs, staging for every thread. `kick`: the pass may give each body its closing
    /// half kick once its force is whole (only when every body is in a block and no contact
    /// comes after the blocks).
    void begin(NeighborList<Dim>& lists, int n_bodies, bool kick, bool virial, bool record, bool capsules);
    /// The lists are being replaced or renumbered: their slots go (the recorded contacts, by
    /// id, stay).
    void forget_lists() { slots_builds_ = -1; }

    /// Runs own(k) for every block, then received(k) (its slots and kicks), shared out over the
    /// calling team (every thread calls this) or all on one thread.
    template <class Own, class Received>
    void run_blocks(int n_blocks, Own&& own, Received&& received);
    /// After the blocks, on one thread: the totals in block order, then the extras' (contacts of
    /// bodies added since the last build).
    void merge(const Guard& extra, const ExactSum<VirialMat>& extra_virial, bool virial, bool record);

    /// Blocks run in the passes so far, and those of them on the spheres' path.
    long blocks_run() const { return blocks_run_; }
    long sphere_blocks_run() const { return sphere_blocks_run_; }
    void count_blocks(long blocks, long sphere_blocks) { blocks_run_ += blocks, sphere_blocks_run_ += sphere_blocks; }
    /// (A gathered solver's: the counts of every process's passes, Domain::gather.)
    void set_blocks_run(long blocks, long sphere_blocks) { blocks_run_ = blocks, sphere_blocks_run_ = sphere_blocks; }

    bool kick() const { return kick_; }
    bool kicked() const { return kicked_; }
    double kick_bad() const { return kick_bad_; }
    int n_active() const { return n_active_; }
    double max_overlap_ratio() const { return max_overlap_ratio_; }
    int max_overlap_body() const { return max_overlap_body_; }
    const VirialMat& pair_virial() const { return pair_virial_; }
    /// The pair moments' exact parts; set_pair_virial: their sum over the processes.
    const ExactSum<VirialMat>& pair_virial_sum() const { return pair_virial_sum_; }
    void set_pair_virial(const ExactSum<VirialMat>& sum) {
        pair_virial_sum_ = sum;
        pair_virial_ = sum.value();
    }
    const std::vector<ContactRecord<Dim>>& contacts() const { return contacts_; }

    Slot* slots() { return slots_.data(); }
    /// Per body, its contacts' sums in the running pass; all zero between passes (whoever reads
    /// a body's sums into its force zeroes them: ForcePass::finish).
    BodySum* sums() { return sums_.data(); }
    /// Body b's force and torque are whole: its contacts' sums go into them (which hold its own
    /// loads), and the sums are zeroed for the next pass.
    [[gnu::always_inline]] void finish(Bodies<Dim>& B, int b) {
        BodySum& s = sums_[b];
        B.force[b] += s.f.value();
        B.torque[b] += s.tq.value();
        s = BodySum::zero();
    }
    int* candidates() { return candidates_.data(); }
    Staging& staging() { return staging_[detail::thread_index()]; }
    std::vector<ContactRecord<Dim>>* block_records(int k) { return &block_records_[k]; }
    std::vector<ContactRecord<Dim>>* extra_records() { return &extra_records_; }
    /// A block's results, stored once per block (neighbouring blocks' tallies share cache
    /// lines: bumped per contact by two threads, the line would bounce between the cores).
    void store_block(int k, const Guard& g, const ExactSum<VirialMat>& virial, bool with_virial) {
        block_guard_[k] = g;
        if (with_virial) block_virial_[k] = virial;
    }
    void store_bad(int k, double bad) { block_bad_[k] = bad; }

  private:
    std::vector<Slot> slots_;
    std::vector<BodySum> sums_;
    long slots_builds_ = -1;  ///< the list build that slots_ belongs to
    std::vector<Staging> staging_;
    std::vector<Guard> block_guard_;
    std::vector<int> candidates_;  ///< per pair: pairs near enough to touch this step, per block
    std::vector<ExactSum<VirialMat>> block_virial_;
    std::vector<std::vector<ContactRecord<Dim>>> block_records_;  ///< per block when recording
    std::vector<ContactRecord<Dim>> extra_records_, contacts_;
    std::vector<double> block_bad_;
    bool kick_ = false, kicked_ = false;
    double kick_bad_ = 0.0;
    /// Blocks taken so far in the running pass (two threads take them from the two ends).
    int blocks_taken_ = 0;
    int received_taken_ = 0;  ///< the same for their slots and kicks
    int n_active_ = 0;
    long blocks_run_ = 0, sphere_blocks_run_ = 0;
    double max_overlap_ratio_ = 0.0;
    int max_overlap_body_ = -1;
    VirialMat pair_virial_ = VirialMat::Zero();
    ExactSum<VirialMat> pair_virial_sum_ = ExactSum<VirialMat>::zero();
};

template <int Dim>
void ForcePass<Dim>::begin(NeighborList<Dim>& lists, int n_bodies, bool kick, bool virial, bool record,
                           bool capsules) {
    const auto& bbf = lists.block_body_first;
    kick_ = kick && lists.n_blocks() >= 1 && bbf.front() == 0 && bbf.back() == n_bodies && lists.extra_pairs.empty() &&
            lists.extra_walls.empty();
    kicked_ = false;
    blocks_taken_ = 0;
    received_taken_ = 0;
    const int n_blocks = lists.n_blocks();
    // The boundary slots start each pass at zero: the pass that reads a slot zeroes it (see
    // the sweep's received), and new lists get new zeroed slots.
    if (lists.n_builds != slots_builds_ || slots_.size() != lists.slot_body.size()) {
        slots_.assign(lists.slot_body.size(), Slot::zero());
        slots_builds_ = lists.n_builds;
    }
    candidates_.resize(lists.pairs.size());
    // (Between passes every sum is zero: a count that changed keeps them so.)
    if (static_cast<int>(sums_.size()) != n_bodies) sums_.assign(n_bodies, BodySum::zero());
    // Second springs of capsule pairs: the lists keep none when they were built (or loaded)
    // without a non-zero one; all zero then.
    if (capsules && lists.pair_xi2.size() != lists.pairs.size()) lists.pair_xi2.assign(lists.pairs.size(), Vec::Zero());
    block_guard_.assign(n_blocks, Guard{});
    if (virial) block_virial_.assign(n_blocks, ExactSum<VirialMat>::zero());
    if (record) {  // (the lists keep their capacity from pass to pass)
        block_records_.resize(n_blocks);
        for (auto& c : block_records_) c.clear();
        extra_records_.clear();
    }
    if (kick_) block_bad_.assign(n_blocks, 0.0);
    // One staging area per thread; they keep their capacity from pass to pass.
    if (static_cast<int>(staging_.size()) < detail::max_threads()) staging_.resize(detail::max_threads());
}

template <int Dim>
template <class Own, class Received>
void ForcePass<Dim>::run_blocks(int n_blocks, Own&& own, Received&& received) {
    // Two threads take the blocks from the two ends (detail::two_ended), other team sizes
    // statically: either way a thread mostly gets the blocks whose bodies it just moved in
    // the sweep (in body order), so they are still in its cache.
    if (detail::two_ended(n_blocks, blocks_taken_, own)) {
#pragma omp barrier
    } else {
#pragma omp for schedule(static)
        for (int k = 0; k < n_blocks; ++k) own(k);
    }
    // The same for the slots and closing kicks: each thread takes up from its own end again,
    // i.e. mostly the blocks it has just computed.
    if (detail::two_ended(n_blocks, received_taken_, received)) {
#pragma omp barrier
    } else {
#pragma omp for schedule(static)
        for (int k = 0; k < n_blocks; ++k) received(k);
    }
}

template <int Dim>
void ForcePass<Dim>::merge(const Guard& extra, const ExactSum<VirialMat>& extra_virial, bool virial, bool record) {
    Guard total;
    for (const Guard& g : block_guard_) {
        total.active += g.active;
        total.take(g);
    }
    total.active += extra.active;
    total.take(extra);
    n_active_ = total.active;
    if (virial) {
        pair_virial_sum_ = ExactSum<VirialMat>::zero();
        for (const auto& v : block_virial_) pair_virial_sum_.add(v);
        pair_virial_sum_.add(extra_virial);
        pair_virial_ = pair_virial_sum_.value();
    }
    if (record) {
        contacts_.clear();
        for (const auto& c : block_records_) contacts_.insert(contacts_.end(), c.begin(), c.end());
        contacts_.insert(contacts_.end(), extra_records_.begin(), extra_records_.end());
    }
    max_overlap_ratio_ = total.ratio;
    max_overlap_body_ = total.body;
    if (kick_) {
        kick_bad_ = 0.0;
        for (double b : block_bad_) kick_bad_ = std::max(kick_bad_, b);
        kicked_ = true;
    }
}

}  // namespace rodem
