// SPDX-License-Identifier: MIT
// NeighborList<Dim>: Verlet lists of sphere pairs and sphere-wall pairs within a skin, built with a
// cell grid (cost linear in the number of spheres) and rebuilt when a sphere has moved more than
// half the skin. Each entry carries its contact's tangential spring, carried over on rebuild, so
// history lookup is O(1) in the force pass. Spheres of one body never pair; nor do two fixed ones.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "rodem/bodies.hpp"
#include "rodem/periodic.hpp"
#include "rodem/walls.hpp"

namespace rodem {

template <int Dim>
struct PairContact {
    int i, j;                       ///< sphere indices, i < j
    typename Space<Dim>::Vec xi;    ///< tangential spring [m]
    typename Space<Dim>::Vec xi2;   ///< second spring: parallel capsules touch at two points
};

template <int Dim>
struct WallContact {
    int sphere, wall;
    typename Space<Dim>::Vec xi, xi2;
};

template <int Dim>
class NeighborList {
  public:
    using Vec = typename Space<Dim>::Vec;

    double skin = 0.0;  ///< [m]
    std::vector<PairContact<Dim>> pairs;
    std::vector<WallContact<Dim>> wall_contacts;
    long n_builds = 0;
    /// For each sphere k, the pairs it is in, [sphere_pairs_first[k], sphere_pairs_first[k+1]) in
    /// sphere_pairs, each as 2 * pair index + (1 if k is the pair's j), in increasing pair order;
    /// and likewise its wall contacts. Summing forces along these lists fixes the order of the
    /// floating-point additions whatever the number of threads.
    std::vector<int> sphere_pairs_first, sphere_pairs, sphere_walls_first, sphere_walls;

    /// Periodic axes: the grid spans the box there and wraps; pair tests use the minimum image.
    void set_periodic(const Periodic<Dim>& p) {
        periodic_ = p;
        invalidate();
    }

    /// Forces a rebuild at the next force pass (bodies were added).
    void invalidate() {
        built_x_.clear();
        moving_spheres_.clear();  // indices may now be past the end of the sphere arrays
        moving_capsules_.clear();
    }

    /// Spheres were renumbered (bodies removed): new_index[old] is the new index or -1. Listed
    /// pairs keep their springs under the new numbering until the rebuild that follows.
    void remap(const std::vector<int>& new_index) {
        std::size_t o = 0;
        for (const auto& p : pairs)
            if (new_index[p.i] >= 0 && new_index[p.j] >= 0) pairs[o++] = {new_index[p.i], new_index[p.j], p.xi, p.xi2};
        pairs.resize(o);
        o = 0;
        for (const auto& w : wall_contacts)
            if (new_index[w.sphere] >= 0) wall_contacts[o++] = {new_index[w.sphere], w.wall, w.xi, w.xi2};
        wall_contacts.resize(o);
        invalidate();
    }

    /// The lists and their reference positions, for checkpoints (restoring them makes the next
    /// rebuilds happen at the same steps, so a restart is bit for bit).
    // Records are written field by field: their padding bytes are not state (2D: the two ints
    // before a 16-byte aligned vector) and must not make equal states differ.
    template <class Out>
    void save(Out& out) const {
        out.put(static_cast<std::uint64_t>(pairs.size()));
        for (const auto& p : pairs) out.put(p.i), out.put(p.j), out.put(p.xi), out.put(p.xi2);
        out.put(static_cast<std::uint64_t>(wall_contacts.size()));
        for (const auto& w : wall_contacts) out.put(w.sphere), out.put(w.wall), out.put(w.xi), out.put(w.xi2);
        out.put(built_x_);
        out.put(moving_spheres_);
        out.put(built_a_);
        out.put(moving_capsules_);
        out.put(n_builds);
    }
    template <class In>
    void load(In& in) {
        std::uint64_t n = 0;
        in.get(n);
        in.need(n * (2 * sizeof(int) + 2 * sizeof(Vec)));
        pairs.resize(n);
        for (auto& p : pairs) in.get(p.i), in.get(p.j), in.get(p.xi), in.get(p.xi2);
        in.get(n);
        in.need(n * (2 * sizeof(int) + 2 * sizeof(Vec)));
        wall_contacts.resize(n);
        for (auto& w : wall_contacts) in.get(w.sphere), in.get(w.wall), in.get(w.xi), in.get(w.xi2);
        in.get(built_x_);
        in.get(moving_spheres_);
        in.get(built_a_);
        in.get(moving_capsules_);
        in.get(n_builds);
        build_index(static_cast<int>(built_x_.size()));
    }

    bool needs_rebuild(const Bodies<Dim>& b) const {
        if (built_x_.size() != b.sphere_x.size()) return true;
        const double lim2 = 0.25 * skin * skin;
        for (int k : moving_spheres_)
            if (periodic_.min_image_of(b.sphere_x[k] - built_x_[k]).squaredNorm() > lim2) return true;
        // A capsule's ends move further than its centre when it turns.
        for (int k : moving_capsules_) {
            const double h = b.sphere_half_length[k];
            const double move = periodic_.min_image_of(b.sphere_x[k] - built_x_[k]).norm() +
                                h * (b.a[b.sphere_body[k]] - built_a_[k]).norm();
            if (move > 0.5 * skin) return true;
        }
        return false;
    }

    void build(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
        ++n_builds;
        const int n = b.n_spheres();
        built_x_ = b.sphere_x;
        moving_spheres_.clear();
        moving_capsules_.clear();
        built_a_.resize(n);
        for (int k = 0; k < n; ++k) {
            built_a_[k] = b.a[b.sphere_body[k]];
            if (b.fixed[b.sphere_body[k]]) continue;
            moving_spheres_.push_back(k);
            if (b.sphere_half_length[k] > 0.0) moving_capsules_.push_back(k);
        }
        build_pairs(b);
        build_walls(b, walls, t);
        build_index(n);
    }

  private:
    void build_index(int n) {
        sphere_pairs_first.assign(n + 1, 0);
        for (const auto& p : pairs) ++sphere_pairs_first[p.i + 1], ++sphere_pairs_first[p.j + 1];
        for (int k = 0; k < n; ++k) sphere_pairs_first[k + 1] += sphere_pairs_first[k];
        sphere_pairs.resize(2 * pairs.size());
        std::vector<int> fill(sphere_pairs_first.begin(), sphere_pairs_first.end() - 1);
        for (std::size_t m = 0; m < pairs.size(); ++m) {
            sphere_pairs[fill[pairs[m].i]++] = static_cast<int>(2 * m);
            sphere_pairs[fill[pairs[m].j]++] = static_cast<int>(2 * m + 1);
        }
        sphere_walls_first.assign(n + 1, 0);
        for (const auto& w : wall_contacts) ++sphere_walls_first[w.sphere + 1];
        for (int k = 0; k < n; ++k) sphere_walls_first[k + 1] += sphere_walls_first[k];
        sphere_walls.resize(wall_contacts.size());
        fill.assign(sphere_walls_first.begin(), sphere_walls_first.end() - 1);
        for (std::size_t m = 0; m < wall_contacts.size(); ++m)
            sphere_walls[fill[wall_contacts[m].sphere]++] = static_cast<int>(m);
    }

    Periodic<Dim> periodic_;
    std::vector<Vec> built_x_, built_a_;
    std::vector<int> moving_spheres_, moving_capsules_;
    std::vector<int> cell_start_, cell_items_, sphere_cell_;
    std::vector<Vec> wrapped_;
    std::vector<PairContact<Dim>> old_pairs_;
    std::vector<int> old_first_;  ///< CSR of old_pairs_ by i
    std::vector<WallContact<Dim>> old_walls_;

    void build_pairs(const Bodies<Dim>& b) {
        const int n = b.n_spheres();
        old_pairs_.swap(pairs);
        pairs.clear();
        old_first_.assign(n + 1, 0);
        for (const auto& p : old_pairs_)
            if (p.i < n) ++old_first_[p.i + 1];
        for (int k = 0; k < n; ++k) old_first_[k + 1] += old_first_[k];
        if (b.n_bodies() < 2 || b.mobile.empty()) return;  // nothing can pair: no grid at all

        // Positions binned: wrapped into the box along periodic axes.
        wrapped_.resize(n);
        for (int k = 0; k < n; ++k) {
            wrapped_[k] = b.sphere_x[k];
            periodic_.wrap(wrapped_[k]);
        }
        Vec lo = wrapped_[0], hi = wrapped_[0];
        double r_max = 0.0;
        for (int k = 0; k < n; ++k) {
            lo = lo.cwiseMin(wrapped_[k]);
            hi = hi.cwiseMax(wrapped_[k]);
            r_max = std::max(r_max, b.sphere_r[k] + b.sphere_half_length[k]);
        }
        for (int a = 0; a < Dim; ++a)
            if (periodic_.axis[a]) lo[a] = periodic_.lo[a], hi[a] = periodic_.hi[a];
        double h = 2.0 * r_max + skin;
        std::array<long, Dim> dims{};
        std::array<double, Dim> size{};  // cell size per axis (periodic axes: the box divided evenly)
        for (;;) {
            long total = 1;
            for (int a = 0; a < Dim; ++a) {
                if (periodic_.axis[a]) {
                    dims[a] = static_cast<long>(periodic_.length(a) / h);
                    if (dims[a] < 3)
                        throw std::runtime_error("periodic box shorter than 3 neighbour cells along an axis");
                    size[a] = periodic_.length(a) / dims[a];
                } else {
                    dims[a] = static_cast<long>((hi[a] - lo[a]) / h) + 1;
                    size[a] = h;
                }
                total *= dims[a];
            }
            if (total <= 4L * n + 64) break;
            h *= 1.5;  // sparse scene: coarser cells keep the grid's memory linear in n
        }
        auto cell_of = [&](const Vec& x, std::array<long, Dim>& c) {
            long idx = 0;
            for (int a = Dim - 1; a >= 0; --a) {
                c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / size[a]), 0L, dims[a] - 1);
                idx = idx * dims[a] + c[a];
            }
            return idx;
        };
        long n_cells = 1;
        for (int a = 0; a < Dim; ++a) n_cells *= dims[a];
        cell_start_.assign(n_cells + 1, 0);
        sphere_cell_.resize(n);
        std::array<long, Dim> c{};
        for (int k = 0; k < n; ++k) {
            sphere_cell_[k] = static_cast<int>(cell_of(wrapped_[k], c));
            ++cell_start_[sphere_cell_[k] + 1];
        }
        for (long k = 0; k < n_cells; ++k) cell_start_[k + 1] += cell_start_[k];
        cell_items_.resize(n);
        {
            std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
            for (int k = 0; k < n; ++k) cell_items_[fill[sphere_cell_[k]]++] = k;
        }
        for (int i = 0; i < n; ++i) {
            const int bi = b.sphere_body[i];
            cell_of(wrapped_[i], c);
            std::array<long, Dim> o{};
            for (int a = 0; a < Dim; ++a) o[a] = -1;
            for (;;) {
                long idx = 0;
                bool ok = true;
                for (int a = Dim - 1; a >= 0; --a) {
                    long ca = c[a] + o[a];
                    if (periodic_.axis[a]) ca = (ca + dims[a]) % dims[a];
                    else if (ca < 0 || ca >= dims[a]) ok = false;
                    idx = idx * dims[a] + ca;
                }
                if (ok) {
                    for (int m = cell_start_[idx]; m < cell_start_[idx + 1]; ++m) {
                        const int j = cell_items_[m];
                        if (j <= i) continue;
                        const int bj = b.sphere_body[j];
                        if (bj == bi || (b.fixed[bi] && b.fixed[bj])) continue;
                        const double cut = b.sphere_r[i] + b.sphere_half_length[i] + b.sphere_r[j] +
                                           b.sphere_half_length[j] + skin;
                        if (periodic_.min_image_of(b.sphere_x[j] - b.sphere_x[i]).squaredNorm() < cut * cut) {
                            const PairContact<Dim>* old = carried(i, j);
                            pairs.push_back({i, j, old ? old->xi : Vec::Zero(), old ? old->xi2 : Vec::Zero()});
                        }
                    }
                }
                int a = 0;
                while (a < Dim && o[a] == 1) o[a++] = -1;
                if (a == Dim) break;
                ++o[a];
            }
        }
    }

    const PairContact<Dim>* carried(int i, int j) const {
        for (int m = old_first_[i]; m < old_first_[i + 1]; ++m)
            if (old_pairs_[m].j == j) return &old_pairs_[m];
        return nullptr;
    }

    void build_walls(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
        old_walls_.swap(wall_contacts);
        wall_contacts.clear();
        std::size_t o = 0;  // old entries are ordered by (wall, sphere): merge
        for (const auto& w : walls) {
            if (!w.active(t)) continue;
            for (int k : moving_spheres_) {
                Vec nrm;
                if (w.overlap(b.sphere_x[k], b.sphere_r[k] + b.sphere_half_length[k], nrm) <= -skin) continue;
                while (o < old_walls_.size() &&
                       (old_walls_[o].wall < w.id || (old_walls_[o].wall == w.id && old_walls_[o].sphere < k)))
                    ++o;
                Vec xi = Vec::Zero(), xi2 = Vec::Zero();
                if (o < old_walls_.size() && old_walls_[o].wall == w.id && old_walls_[o].sphere == k)
                    xi = old_walls_[o].xi, xi2 = old_walls_[o].xi2;
                wall_contacts.push_back({k, w.id, xi, xi2});
            }
        }
    }
};

}  // namespace rodem
