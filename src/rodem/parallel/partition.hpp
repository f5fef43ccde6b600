// SPDX-License-Identifier: MIT
// The decomposition of space into one box per rank: recursive coordinate bisection (RCB) of the
// bodies' centres, weighted by their cost. balance() computes the cuts (Zoltan in the MPI build;
// one box for everything in the serial one); every rank then holds the same tree of cuts, a
// copy of Zoltan's, and answers owner() and ranks_within() from it locally (no Zoltan call per
// query, safe from any thread).
//
// A point on a cut belongs to the box below it, as in Zoltan: boxes are (lo, hi] along each
// axis, and infinite on the outer faces. A rank's box may be empty (lo >= hi along some axis),
// when there are fewer distinct points than ranks: it holds nothing. Before the first balance()
// rank 0 owns everything.
#pragma once
#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rodem/parallel/comm.hpp"

namespace rodem::parallel {

template <int Dim>
class Partition {
    static_assert(Dim == 2 || Dim == 3);

  public:
    using Point = std::array<double, Dim>;

    Partition() { set_tree({}, -1, 1); }

    /// Collective: new cuts from the points each rank owns now (body centres), their weights
    /// (cost) and their global ids. Depends only on the points and weights, not on the history:
    /// a restarted run gets the same boxes. With no point on any rank the cuts stay as they were.
    void balance(Comm& comm, const std::vector<Point>& points, const std::vector<double>& weights,
                 const std::vector<long>& ids);

    /// The rank whose box holds x; the same on every rank.
    int owner(const Point& x) const {
        int c = root_;
        while (c >= 0) c = x[nodes_[c].dim] <= nodes_[c].cut ? nodes_[c].lower : nodes_[c].upper;
        return -c - 1;
    }

    /// Every rank whose box comes within `reach` of x along each axis (the box x +- reach meets
    /// it), empty boxes left out and the owner always in, in ascending order. A NaN reach
    /// reaches everything.
    void ranks_within(const Point& x, double reach, std::vector<int>& out) const {
        if (!(reach >= 0.0)) reach = reach < 0.0 ? 0.0 : inf;
        out.clear();
        collect(root_, x, reach, out);
        if (const int o = owner(x); std::find(out.begin(), out.end(), o) == out.end()) out.push_back(o);
        std::sort(out.begin(), out.end());
    }

    /// Whether rank's box is not empty and comes within reach of x: what ranks_within() tests.
    bool within(int rank, const Point& x, double reach) const {
        if (rank < 0 || rank >= parts()) return false;
        for (int d = 0; d < Dim; ++d)
            if (!(lo_[rank][d] < hi_[rank][d] && x[d] - reach <= hi_[rank][d] && x[d] + reach >= lo_[rank][d]))
                return false;
        return true;
    }

    /// Number of boxes: comm.size() after balance(), 1 before.
    int parts() const { return static_cast<int>(lo_.size()); }
    /// A rank's box; a rank without one (before balance()) gets the empty box (+inf, -inf].
    Point box_lo(int rank) const { return rank >= 0 && rank < parts() ? lo_[rank] : filled(inf); }
    Point box_hi(int rank) const { return rank >= 0 && rank < parts() ? hi_[rank] : filled(-inf); }

    /// The smallest width, along any axis, of the boxes clipped to the domain, among those that
    /// meet its inside (the others' ranks own nothing in it); 0 if none does. A subdomain
    /// thinner than the contact reach would need ghosts of ghosts.
    double thinnest(const Point& domain_lo, const Point& domain_hi) const {
        double least = inf;
        for (int r = 0; r < parts(); ++r) {
            double w = inf;
            for (int d = 0; d < Dim; ++d)
                w = std::min(w, std::min(hi_[r][d], domain_hi[d]) - std::max(lo_[r][d], domain_lo[d]));
            if (w > 0.0) least = std::min(least, w);
        }
        return least < inf ? least : 0.0;
    }

    /// Collective: the largest weight over the mean weight (1 when all are 0). The weights are
    /// summed in rank order on every rank, so that every rank gets the same bits.
    double imbalance(Comm& comm, double my_weight) const {
        std::string mine(sizeof my_weight, '\0');
        std::memcpy(mine.data(), &my_weight, sizeof my_weight);
        double total = 0.0, largest = -inf;
        for (const std::string& s : comm.all_gather(mine)) {
            double w = 0.0;
            std::memcpy(&w, s.data(), sizeof w);
            total += w, largest = std::max(largest, w);
        }
        const double mean = total / comm.size();
        return mean > 0.0 ? largest / mean : 1.0;
    }

  private:
    static constexpr double inf = std::numeric_limits<double>::infinity();
    static Point filled(double v) {
        Point p;
        p.fill(v);
        return p;
    }

    /// A cut: at or below it (x[dim] <= cut) the subtree `lower`, else `upper`. A child c < 0
    /// is the leaf of rank -c - 1.
    struct Node {
        int dim;
        double cut;
        int lower, upper;
    };

    void collect(int c, const Point& x, double reach, std::vector<int>& out) const {
        if (c < 0) {
            if (within(-c - 1, x, reach)) out.push_back(-c - 1);
            return;
        }
        const Node& n = nodes_[c];
        if (x[n.dim] - reach <= n.cut) collect(n.lower, x, reach, out);
        if (x[n.dim] + reach >= n.cut) collect(n.upper, x, reach, out);
    }

    /// The tree of cuts over `parts` ranks (each a leaf once), and the boxes it makes: below a
    /// cut the box ends there, above it starts there (a cut outside its subtree's box, as
    /// Zoltan makes for a subtree without points, empties one side).
    void set_tree(std::vector<Node> nodes, int root, int parts) {
        nodes_ = std::move(nodes), root_ = root;
        lo_.assign(static_cast<std::size_t>(parts), filled(inf));
        hi_.assign(static_cast<std::size_t>(parts), filled(-inf));
        std::vector<int> seen(static_cast<std::size_t>(parts), 0);
        struct Visit {
            int c;
            Point lo, hi;
        };
        std::vector<Visit> stack{{root_, filled(-inf), filled(inf)}};
        std::size_t visits = 0;  // a cycle would never end
        while (!stack.empty()) {
            if (++visits > 2 * nodes_.size() + 1) throw std::runtime_error("Partition: a bad tree of cuts");
            Visit v = stack.back();
            stack.pop_back();
            if (v.c < 0) {
                const int r = -v.c - 1;
                if (r >= parts || seen[r]++) throw std::runtime_error("Partition: a bad tree of cuts");
                lo_[r] = v.lo, hi_[r] = v.hi;
                continue;
            }
            if (v.c >= static_cast<int>(nodes_.size()) || nodes_[v.c].dim < 0 || nodes_[v.c].dim >= Dim)
                throw std::runtime_error("Partition: a bad tree of cuts");
            const Node& n = nodes_[v.c];
            Visit lower{n.lower, v.lo, v.hi}, upper{n.upper, v.lo, v.hi};
            lower.hi[n.dim] = std::min(v.hi[n.dim], n.cut);
            upper.lo[n.dim] = std::max(v.lo[n.dim], n.cut);
            stack.push_back(upper), stack.push_back(lower);
        }
        if (std::count(seen.begin(), seen.end(), 1) != parts) throw std::runtime_error("Partition: a bad tree of cuts");
    }

    std::vector<Point> lo_, hi_;
    std::vector<Node> nodes_;
    int root_ = -1;
};

extern template class Partition<2>;
extern template class Partition<3>;

}  // namespace rodem::parallel
