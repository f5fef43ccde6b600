// SPDX-License-Identifier: MIT
// The decomposition of space into one box per rank: recursive coordinate bisection (RCB) of the
// bodies' centres, weighted by their cost. balance() computes the cuts (Zoltan in the MPI build;
// one box for everything in the serial one); every rank then holds the same boxes, and answers
// owner() and ranks_within() locally, from its own tree of the cuts (no Zoltan call per query,
// safe from any thread).
//
// Boxes are half-open: a point on a cut belongs to the box above it. Outer faces are infinite.
// Before the first balance() rank 0 owns everything.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rodem/parallel/comm.hpp"

namespace rodem::parallel {

template <int Dim>
class Partition {
    static_assert(Dim == 2 || Dim == 3);

  public:
    using Point = std::array<double, Dim>;

    Partition() { set_boxes({filled(-inf)}, {filled(inf)}); }

    /// Collective: new cuts from the points each rank owns now (body centres), their weights
    /// (cost) and their global ids. Depends only on the points and weights, not on the history:
    /// a restarted run gets the same boxes. With no point on any rank the cuts stay as they were.
    void balance(Comm& comm, const std::vector<Point>& points, const std::vector<double>& weights,
                 const std::vector<long>& ids);

    /// The rank whose box holds x; the same on every rank.
    int owner(const Point& x) const {
        int c = root_;
        while (c >= 0) c = x[nodes_[c].dim] < nodes_[c].cut ? nodes_[c].lower : nodes_[c].upper;
        return -c - 1;
    }

    /// Every rank whose box comes within `reach` of x along each axis (the box x +- reach meets
    /// it), the owner always included, in ascending order. A NaN reach reaches everything.
    void ranks_within(const Point& x, double reach, std::vector<int>& out) const {
        if (!(reach >= 0.0)) reach = reach < 0.0 ? 0.0 : inf;
        out.clear();
        collect(root_, x, reach, out);
        if (const int o = owner(x); std::find(out.begin(), out.end(), o) == out.end()) out.push_back(o);
        std::sort(out.begin(), out.end());
    }

    /// Whether rank's box comes within reach of x: what ranks_within() tests.
    bool within(int rank, const Point& x, double reach) const {
        if (rank < 0 || rank >= parts()) return false;
        for (int d = 0; d < Dim; ++d)
            if (!(x[d] - reach <= hi_[rank][d] && x[d] + reach >= lo_[rank][d])) return false;
        return true;
    }

    /// Number of boxes: comm.size() after balance(), 1 before.
    int parts() const { return static_cast<int>(lo_.size()); }
    /// A rank's box; a rank without one (before balance()) gets the empty box (+inf, -inf).
    Point box_lo(int rank) const { return rank >= 0 && rank < parts() ? lo_[rank] : filled(inf); }
    Point box_hi(int rank) const { return rank >= 0 && rank < parts() ? hi_[rank] : filled(-inf); }

    /// The smallest width, along any axis, of any box clipped to the domain (0 for a box
    /// outside it): a subdomain thinner than the contact reach would need ghosts of ghosts.
    double thinnest(const Point& domain_lo, const Point& domain_hi) const {
        double w = inf;
        for (int r = 0; r < parts(); ++r)
            for (int d = 0; d < Dim; ++d)
                w = std::min(w, std::min(hi_[r][d], domain_hi[d]) - std::max(lo_[r][d], domain_lo[d]));
        return std::max(w, 0.0);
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

    /// A cut: below it (x[dim] < cut) the subtree `lower`, else `upper`. A child c < 0 is the
    /// leaf of rank -c - 1.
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
        if (!(x[n.dim] - reach > n.cut)) collect(n.lower, x, reach, out);
        if (!(x[n.dim] + reach < n.cut)) collect(n.upper, x, reach, out);
    }

    /// The boxes (one per rank), and the tree of cuts rebuilt from them.
    void set_boxes(std::vector<Point> lo, std::vector<Point> hi) {
        lo_ = std::move(lo), hi_ = std::move(hi);
        nodes_.clear();
        std::vector<int> all(lo_.size());
        for (std::size_t r = 0; r < all.size(); ++r) all[r] = static_cast<int>(r);
        root_ = split(all);
    }

    /// The subtree of these ranks' boxes: a plane that has each box wholly on one side (RCB's
    /// boxes always have one), the most even split of the ranks first. A box of no thickness on
    /// the plane goes below it (it holds no point either way).
    int split(const std::vector<int>& ranks) {
        const std::size_t n = ranks.size();
        if (n == 1) return -ranks[0] - 1;
        int best_dim = -1;
        double best_cut = 0.0;
        std::size_t best_gap = n;  // |below - above|: every real split has less
        for (int d = 0; d < Dim; ++d)
            for (int c : ranks) {
                const double cut = hi_[c][d];
                if (!std::isfinite(cut)) continue;
                std::size_t below = 0;
                bool clean = true;
                for (int r : ranks)
                    if (hi_[r][d] <= cut)
                        ++below;
                    else if (lo_[r][d] < cut)
                        clean = false;
                if (!clean || below == 0 || below == n) continue;
                const std::size_t gap = 2 * below > n ? 2 * below - n : n - 2 * below;
                if (gap < best_gap || (gap == best_gap && d == best_dim && cut < best_cut))
                    best_dim = d, best_cut = cut, best_gap = gap;
            }
        if (best_dim < 0) throw std::runtime_error("Partition: the boxes are not a bisection of space");
        std::vector<int> lower, upper;
        for (int r : ranks) (hi_[r][best_dim] <= best_cut ? lower : upper).push_back(r);
        const int at = static_cast<int>(nodes_.size());
        nodes_.push_back({best_dim, best_cut, 0, 0});
        const int l = split(lower), u = split(upper);
        nodes_[at].lower = l, nodes_[at].upper = u;
        return at;
    }

    std::vector<Point> lo_, hi_;
    std::vector<Node> nodes_;
    int root_ = -1;
};

extern template class Partition<2>;
extern template class Partition<3>;

}  // namespace rodem::parallel
