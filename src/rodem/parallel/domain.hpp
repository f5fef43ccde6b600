// SPDX-License-Identifier: MIT
// Domain<Dim>: a Solver's bodies shared out between the processes of a distributed run
// (docs/parallel.md). Space is cut into one box per process by recursive coordinate bisection
// (Partition); a process owns the bodies whose centres lie in its box, moves them, and holds
// ghosts: copies of the bodies within reach of its box that others own, refreshed every step.
// Every process computes every contact of its own bodies, ghosts included, and the contact sums
// are exact (exact_sum.hpp): each body's force is the serial run's, bit for bit, whatever the
// number of processes. Nothing is summed across processes but integers and exact maxima.
//
// At every neighbour rebuild the bodies are shared out afresh (redistribute): each owner sends
// each of its bodies, whole, to every process that will hold it, with the springs of its
// contacts with bodies of higher id (the lower id's owner always evaluates that contact, so its
// spring is current there); every process then holds its bodies in id order, or in cell order
// in a large scene, as a serial run renumbers them. Between rebuilds only the ghosts' motion
// travels (refresh).
#pragma once
#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rodem/exact_sum.hpp"
#include "rodem/parallel/comm.hpp"
#include "rodem/parallel/partition.hpp"
#include "rodem/solver.hpp"

namespace rodem {

namespace detail {
template <int Dim>
std::array<double, Dim> point_of(const typename Space<Dim>::Vec& x) {
    std::array<double, Dim> p{};
    for (int a = 0; a < Dim; ++a) p[a] = x[a];
    return p;
}
}  // namespace detail

/// A distributed run that cannot go on as asked (too many processes for the scene): the
/// command line names the scene with it, as for a SceneError.
struct DomainError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

template <int Dim>
class Domain {
  public:
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using Point = std::array<double, Dim>;

    explicit Domain(parallel::Comm& comm) : comm_(comm) {}
    parallel::Comm& comm() const { return comm_; }

    /// Once, at the start, process 0 holding the whole scene (a Solver built from it, or
    /// restored) and the others no body (Solver(scene, constants)): cuts space by the bodies'
    /// costs, and process 0 sends each process its share. Collective.
    void distribute(Solver<Dim>& s);
    /// At every neighbour rebuild, before the lists are built: bodies to their owners, ghosts to
    /// whoever needs them, with their springs. Collective.
    void redistribute(Solver<Dim>& s);
    /// Between rebuilds, after the bodies moved: the ghosts' new motion from their owners.
    void refresh(Solver<Dim>& s);
    /// After the lists are built (Solver::update_neighbors), collective: each process keeps
    /// refreshing only the ghosts its lists pair with; the others travel at the next share only
    /// (no listed contact reads them). Both ends of each route cut their lists alike.
    void prune_ghosts(const Solver<Dim>& s);
    /// After a force pass: each ghost's share of the forces of the contacts computed here (every
    /// pair is computed on one process: where its first body, the lower id, is owned) goes to
    /// the body's owner, which adds it to its own exact sums; the ghosts' sums are zeroed.
    void return_forces(Solver<Dim>& s);
    /// Every process's own bodies, in id order, into `whole` on process 0 (a solver of the same
    /// scene, for the outputs and checkpoints; its lists hold the springs alone, to be rebuilt),
    /// with s's time, step and box. Collective.
    void gather(const Solver<Dim>& s, Solver<Dim>& whole) const;
    /// The same of one process's solver `s` that holds every body (no Comm): so a single
    /// process's checkpoint is the one a distributed run writes, byte for byte.
    static void gather_alone(const Solver<Dim>& s, Solver<Dim>& whole);

    /// What every process holds of `mine`, (id, value) pairs of plain values, on every process in
    /// id order: for sums over bodies in the order a serial run takes them.
    template <class T>
    std::vector<std::pair<int, T>> all_by_id(const std::vector<std::pair<int, T>>& mine) const {
        return by_id(mine, true);
    }
    /// The same on process 0 only (what only it writes); empty on the others.
    template <class T>
    std::vector<std::pair<int, T>> root_by_id(const std::vector<std::pair<int, T>>& mine) const {
        return by_id(mine, false);
    }

    /// An exact sum over the processes (its parts summed exactly, so in any order).
    template <class T>
    ExactSum<T> sum(const ExactSum<T>& mine) const {
        std::string bytes(sizeof(mine), '\0');
        std::memcpy(bytes.data(), static_cast<const void*>(&mine), sizeof(mine));
        ExactSum<T> total = ExactSum<T>::zero();
        for (const std::string& part : comm_.all_gather(bytes)) {
            ExactSum<T> p = ExactSum<T>::zero();
            std::memcpy(static_cast<void*>(&p), part.data(), sizeof(p));
            total.add(p);
        }
        return total;
    }

    /// How far from its box a process holds ghosts [m]: two body reaches and two largest half
    /// skins, the furthest apart two centres can be and still list a contact.
    double reach() const { return reach_; }
    const parallel::Partition<Dim>& partition() const { return partition_; }
    /// Whether this process owns a body centred at x.
    bool owns(const Vec& x) const { return partition_.owner(detail::point_of<Dim>(x)) == comm_.rank(); }
    /// Rebuilds between re-cuts of space, when the bodies' cost is out of balance by more than
    /// `imbalance` (the most loaded process over the mean).
    long rebalance_every = 20;
    double imbalance = 1.1;
    /// Runs `work`, adding its seconds to this process's phase p (phase::Phase; summary.json's
    /// "processes": where the stepping time goes).
    template <class Work>
    void timed(phase::Phase p, Work&& work) {
        const auto began = std::chrono::steady_clock::now();
        work();
        seconds_[p] += std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    }
    const std::array<double, phase::count>& phase_seconds() const { return seconds_; }
    void reset_phases() { seconds_.fill(0.0); }
    /// Per body held, whether it is a mobile body owned here with ghosts elsewhere that the
    /// lists pair with (set by prune_ghosts): its force is whole only after return_forces, so
    /// its closing kick waits until then; and those bodies, ascending.
    const std::vector<char>& kick_later() const { return kick_later_; }
    const std::vector<int>& kicked_later() const { return kicked_later_; }
    /// The most bodies this process has held at once: what it built or restored of the scene
    /// before the share-out (process 0 all of them), and its share, owned and ghosts, since.
    long held_max() const { return held_max_; }
    /// Ghosts this process holds, and bodies it owns.
    long n_ghosts() const { return n_ghosts_; }
    long n_owned() const { return n_owned_; }
    /// Shares so far (the start and every rebuild).
    long shares() const { return builds_; }
    /// Ghosts that move (refreshed every step).
    long n_ghosts_refreshed() const {
        long n = 0;
        for (const auto& g : ghost_from_) n += static_cast<long>(g.size());
        return n;
    }

  private:
    /// all_by_id, root_by_id.
    template <class T>
    std::vector<std::pair<int, T>> by_id(const std::vector<std::pair<int, T>>& mine, bool everywhere) const {
        using Item = std::pair<int, T>;
        std::string bytes(mine.size() * sizeof(Item), '\0');
        if (!mine.empty()) std::memcpy(bytes.data(), static_cast<const void*>(mine.data()), bytes.size());
        std::vector<Item> all;
        for (const std::string& part : everywhere ? comm_.all_gather(bytes) : comm_.gather(bytes)) {
            const std::size_t n = part.size() / sizeof(Item), at = all.size();
            all.resize(at + n);
            if (n) std::memcpy(static_cast<void*>(all.data() + at), part.data(), part.size());
        }
        std::sort(all.begin(), all.end(), [](const Item& a, const Item& b) { return a.first < b.first; });
        return all;
    }

    /// A contact spring on the way, named by the bodies' ids and the spheres' places in them.
    struct PairSpring {
        int id_i, k_i, id_j, k_j;
        Vec xi, xi2;
    };
    struct WallSpring {
        int k, wall;
        Vec xi, xi2;
    };
    /// A ghost's motion on the way (refresh), after its id.
    static constexpr std::size_t record_bytes() {
        using AngVel = typename S::AngVel;
        return 3 * sizeof(Vec) + sizeof(typename S::Orientation) + 3 * sizeof(AngVel) + 2 * sizeof(double);
    }

    /// The ghosts' reach for bodies whose half skins are at most half_skin_max [m].
    void set_reach(const Solver<Dim>& s, double half_skin_max);
    /// Per body, the listed contacts whose spring is held: its pairs as the first body (m >= 0:
    /// pairs[m], else extra_pairs[-1 - m]) and its wall contacts (the same for wall_contacts and
    /// extra_walls), each in list order; body b's are [first[b], first[b + 1]).
    struct BodySprings {
        std::vector<int> pair_first, pairs, wall_first, walls;
    };
    /// The owner's bytes of body b: every field, its spheres, its half skin [m] for the next
    /// lists, its springs with later bodies.
    static void pack(const Solver<Dim>& s, int b, bool owned, double half_skin, const BodySprings& springs,
                     std::string& out);
    /// Appends the body of `in` at `pos` (after its length) to the bodies, its half skin to
    /// half_skins, its springs to the lists.
    static void unpack(Solver<Dim>& s, std::string_view in, std::size_t& pos, std::vector<double>& half_skins,
                       std::vector<PairSpring>& pair_springs, std::vector<WallSpring>& wall_springs);
    static BodySprings springs_by_body(const Solver<Dim>& s);
    static void install(Solver<Dim>& s, const std::vector<PairSpring>& ps, const std::vector<WallSpring>& ws);
    void rebalance(Solver<Dim>& s, bool always);
    /// Sends every body this process owns (first: process 0 sends every body) to whoever will
    /// hold it, and keeps what it receives, in id order (cell order from Solver::sort_threshold
    /// spheres).
    void share(Solver<Dim>& s, bool first);
    /// A body's reference at the last build: its pose and half skin [m] there.
    struct Reference {
        int id;
        Vec x, a;
        double h;
    };
    static void clear_bodies(Solver<Dim>& s);
    /// The share-out's build references of the bodies s holds, in their order, from process 0's
    /// (by id there; empty elsewhere). Collective.
    std::vector<Reference> references_from_root(const Solver<Dim>& s, const std::vector<Reference>& by_id);
    /// The refresh's routes, from the bodies now held.
    void list_ghosts(const Solver<Dim>& s);
    /// The processes within reach of a body at x (of any of its periodic images), its owner among them.
    void ranks_near(const Solver<Dim>& s, const Vec& x, std::vector<int>& out) const;
    /// Every owner's references, on process 0 by id; none where some list is stale (the next
    /// step rebuilds anyway). Collective.
    std::optional<std::vector<Reference>> gather_reference(const Solver<Dim>& s) const;
    /// The references of the bodies s owns, into out (id, centre, axis, half skin).
    static void own_references(const Solver<Dim>& s, std::string& out);
    /// References from every process's bytes (own_references), by id.
    static std::vector<Reference> parse_references(const std::vector<std::string>& all);
    /// The bodies s owns, packed for a gather.
    static std::string own_packages(const Solver<Dim>& s);
    /// Process 0's part of a gather: every process's packages into `whole`, in id order, with
    /// s's time, step and box, and the references when there are.
    static void assemble(const Solver<Dim>& s, const std::vector<std::string>& parts,
                         const std::optional<std::vector<Reference>>& refs, Solver<Dim>& whole);
    /// Into the gathered `whole`: the last build's reference, so that a restart builds those
    /// lists again (NeighborList::springs_only).
    static void set_reference(const Solver<Dim>& s, const std::vector<Reference>& refs, Solver<Dim>& whole);
    /// Refuses (DomainError) a cut with a box thinner than the reach.
    void check_thickness(const Solver<Dim>& s) const;
    /// The grown skins' census over the processes (NeighborList::next_half_skins): the counts of
    /// close partners go from the ghosts to their owners along the refresh's routes, the
    /// reference speed is selected over every process's speeds.
    class Census;
    friend class Census;

    parallel::Comm& comm_;
    parallel::Partition<Dim> partition_;
    double reach_ = 0.0;
    long builds_ = 0;
    long n_ghosts_ = 0, n_owned_ = 0, held_max_ = 0;
    /// Per process: the owned bodies (indices) whose ghosts it holds, and the ghosts here
    /// (indices) from each process, both in id order (so both ends agree on a route's order).
    std::vector<std::vector<int>> ghost_to_, ghost_from_;
    std::vector<int> ghost_sources_;  ///< the processes ghost_from_ names, ascending (refresh's sources)
    std::vector<int> ghost_sinks_;    ///< the processes ghost_to_ names, ascending (return_forces' sources)
    std::array<double, phase::count> seconds_{};
    std::vector<std::string> share_out_;  ///< share's packages per process, kept for their capacity
    std::vector<char> kick_later_;
    std::vector<int> kicked_later_;
    /// The routes' messages, one per process, kept from step to step (their capacity with them).
    std::vector<std::string> route_out_, route_in_;
    /// route_out_, each emptied, for the processes `to`.
    std::vector<std::string>& routes_to(const std::vector<int>& to) {
        route_out_.resize(static_cast<std::size_t>(comm_.size())), route_in_.resize(route_out_.size());
        for (int r : to) route_out_[r].clear();
        return route_out_;
    }
};

// Compiled once per dimension beside the solver (instantiate_2d.cpp, instantiate_3d.cpp).
extern template class Domain<2>;
extern template class Domain<3>;

}  // namespace rodem
