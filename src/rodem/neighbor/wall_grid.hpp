// SPDX-License-Identifier: MIT
// WallGrid<Dim>: the finite walls (polygons, segments, mesh triangles) binned by their bounding
// boxes in a uniform grid, so that the walls near a body are found without visiting them all
// (a mesh of 1e5 triangles). Planes, and walls every sphere lists, are always candidates.
// Rebuilt with the neighbour lists, from the walls' current poses.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "rodem/walls.hpp"

namespace rodem {

template <int Dim>
class WallGrid {
  public:
    using Vec = typename Space<Dim>::Vec;
    /// Walls fewer than this are visited one by one (the grid would cost more).
    static constexpr std::size_t min_walls = 32;

    bool valid() const { return valid_; }

    /// Bins the walls active at t [s]; `body_size` [m]: about the largest body's reach, a
    /// lower bound on the cell size.
    void build(const std::vector<Wall<Dim>>& walls, double t, double body_size) {
        valid_ = walls.size() >= min_walls;
        if (!valid_) return;
        always_.clear();
        Vec lo = Vec::Constant(1e300), hi = Vec::Constant(-1e300);
        double extent = 0.0;
        int n_finite = 0;
        for (const auto& w : walls) {
            if (!w.active(t)) continue;
            if (w.kind == WallKind::plane || w.unbounded()) {
                always_.push_back(w.id);
                continue;
            }
            Vec a, b;
            box(w, a, b);
            lo = lo.cwiseMin(a), hi = hi.cwiseMax(b);
            extent += (b - a).maxCoeff();
            ++n_finite;
        }
        if (n_finite == 0) {  // (planes only: nothing to bin)
            valid_ = false;
            return;
        }
        lo_ = lo;
        h_ = std::max(n_finite > 0 ? extent / n_finite : 1.0, body_size);
        // At most about 2^22 cells.
        const Vec span = (hi - lo).cwiseMax(Vec::Constant(0.0));
        double cells = 1.0;
        for (int a = 0; a < Dim; ++a) cells *= span[a] / h_ + 1.0;
        if (cells > 4194304.0) h_ *= std::pow(cells / 4194304.0, 1.0 / Dim);
        long total = 1;
        for (int a = 0; a < Dim; ++a) n_[a] = static_cast<long>(span[a] / h_) + 1, total *= n_[a];
        first_.assign(total + 1, 0);
        auto each_cell = [&](const Wall<Dim>& w, auto&& f) {
            Vec a, b;
            box(w, a, b);
            std::array<long, Dim> c0{}, c1{};
            cell_range(a, b, c0, c1);
            visit(c0, c1, f);
        };
        for (const auto& w : walls)
            if (w.active(t) && w.kind != WallKind::plane && !w.unbounded()) each_cell(w, [&](long c) { ++first_[c + 1]; });
        for (long c = 0; c < total; ++c) first_[c + 1] += first_[c];
        items_.assign(first_.back(), 0);
        std::vector<int> fill(first_.begin(), first_.end() - 1);
        for (const auto& w : walls)
            if (w.active(t) && w.kind != WallKind::plane && !w.unbounded())
                each_cell(w, [&](long c) { items_[fill[c]++] = w.id; });
    }

    /// The walls that may come within `reach` [m] of x, in increasing id, into `out`; `seen` is
    /// the caller's scratch of one flag per wall, all false (left so).
    void gather(const Vec& x, double reach, std::vector<int>& out, std::vector<char>& seen) const {
        out.clear();
        for (int q : always_) out.push_back(q), seen[q] = 1;
        std::array<long, Dim> c0{}, c1{};
        cell_range(Vec(x - Vec::Constant(reach)), Vec(x + Vec::Constant(reach)), c0, c1);
        visit(c0, c1, [&](long c) {
            for (int e = first_[c]; e < first_[c + 1]; ++e)
                if (!seen[items_[e]]) seen[items_[e]] = 1, out.push_back(items_[e]);
        });
        for (int q : out) seen[q] = 0;
        std::sort(out.begin(), out.end());
    }

  private:
    static void box(const Wall<Dim>& w, Vec& a, Vec& b) {
        a = b = w.vertices[0];
        for (const Vec& v : w.vertices) a = a.cwiseMin(v), b = b.cwiseMax(v);
    }
    void cell_range(const Vec& a, const Vec& b, std::array<long, Dim>& c0, std::array<long, Dim>& c1) const {
        for (int k = 0; k < Dim; ++k) {
            const double top = static_cast<double>(n_[k] - 1);
            c0[k] = static_cast<long>(std::clamp(std::floor((a[k] - lo_[k]) / h_), 0.0, top));
            c1[k] = static_cast<long>(std::clamp(std::floor((b[k] - lo_[k]) / h_), 0.0, top));
            if (b[k] < lo_[k] || a[k] > lo_[k] + h_ * static_cast<double>(n_[k])) c1[k] = c0[k] - 1;  // outside: none
        }
    }
    template <class F>
    void visit(const std::array<long, Dim>& c0, const std::array<long, Dim>& c1, F&& f) const {
        for (int k = 0; k < Dim; ++k)
            if (c1[k] < c0[k]) return;
        std::array<long, Dim> c = c0;
        while (true) {
            long idx = 0;
            for (int k = Dim - 1; k >= 0; --k) idx = idx * n_[k] + c[k];
            f(idx);
            int k = 0;
            while (k < Dim && ++c[k] > c1[k]) c[k] = c0[k], ++k;
            if (k == Dim) return;
        }
    }

    bool valid_ = false;
    Vec lo_ = Vec::Zero();
    double h_ = 1.0;
    std::array<long, Dim> n_{};
    std::vector<int> first_, items_, always_;
};

}  // namespace rodem
