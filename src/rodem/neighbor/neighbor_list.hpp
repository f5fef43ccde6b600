// SPDX-License-Identifier: MIT
// NeighborList<Dim>: Verlet lists of sphere pairs and sphere-wall pairs within a skin, built with a
// cell grid (cost linear in the number of spheres) and rebuilt when a sphere has moved more than
// half the skin (its body's own half skin: fast bodies in free flight get larger ones, see
// set_half_skins). Each entry carries its contact's tangential spring, carried over on rebuild, so
// history lookup is O(1) in the force pass. Spheres of one body never pair; nor do two fixed ones.
//
// Periodic axes: each pair stores the image shift of its second sphere found at the build, and
// bodies are wrapped into the box only at builds (as LAMMPS remaps atoms at reneighbouring), so
// the force pass needs no minimum-image search; between builds a body is at most its half skin
// outside the box.
//
// Blocks: the bodies are cut into contiguous ranges holding about equal numbers of contacts. The
// force pass runs block by block (in parallel); a block adds its contacts' forces straight into
// its own bodies, and a pair whose second body lies in a later block leaves that body's share in
// a slot that the later block adds after its own contacts. The blocks depend on the lists only,
// never on the number of threads, so every body sums its forces in the same order whatever the
// number of threads: bit-identical results.
//
// Insertion: a body added while the lists are current (a poured rod) gets its pairs and wall
// contacts listed on their own ("extras", from the last build's cell grid), which the force pass
// runs after the blocks; the next build takes them into the lists with their springs.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "rodem/bodies.hpp"
#include "rodem/geometry/segment.hpp"
#include "rodem/periodic.hpp"
#include "rodem/walls.hpp"

namespace rodem {

namespace detail {
/// Cells of size h along an extent [m], at most 2^40 (the caller coarsens h until the grid's total
/// is linear in the spheres; the cap keeps the conversion defined for any finite extent).
inline long cells_along(double extent, double h) {
    const double cells = extent / h;
    return cells < 1099511627776.0 ? static_cast<long>(cells) + 1 : 1099511627776L;
}
}  // namespace detail

template <int Dim>
struct PairContact {
    int i, j;                       ///< sphere indices, i < j
    typename Space<Dim>::Vec xi;    ///< tangential spring [m]
    int bi = 0, bj = 0;             ///< their bodies
    int image = 0;                  ///< index into NeighborList::shift of the image of j nearest i
    int slot = -1;                  ///< boundary slot of j's share (j in a later block), else -1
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
    static constexpr int n_images = Dim == 3 ? 27 : 9;

    double skin = 0.0;  ///< [m]
    /// Per-body skins: a body that moves fast at a build gets a skin up to this many times
    /// `skin` (see set_half_skins); 1 = the classic uniform skin.
    double skin_growth = 1.0;
    /// The fraction of mobile bodies whose speed sets the reference for the grown skins.
    double skin_quantile = 0.9;
    /// Contacts per block aimed at (the blocks are the units of parallel work).
    long block_contacts = 4096;
    /// Ordered by first sphere (so by first body and block); wall contacts by (sphere, wall).
    std::vector<PairContact<Dim>> pairs;
    /// The second springs of the pairs (parallel capsules touch at two points), pair_xi2[m] of
    /// pairs[m]; empty, meaning all zero, when no sphere had a core segment at the last build.
    /// Kept apart so that a pair record is 48 bytes, not 72 (3D): a third less list memory for
    /// rods of spheres, which never hold one.
    std::vector<Vec> pair_xi2;
    std::vector<WallContact<Dim>> wall_contacts;
    /// Contacts of bodies added since the last build (see add_body), in the order they came;
    /// the force pass runs them after the blocks, on one thread. The next build takes them in.
    std::vector<PairContact<Dim>> extra_pairs;
    std::vector<Vec> extra_xi2;  ///< second springs of extra_pairs (always as many)
    std::vector<WallContact<Dim>> extra_walls;
    long n_builds = 0;
    /// Image shifts [m]: shift[0] is zero; a pair adds shift[image] to its second sphere.
    std::array<Vec, n_images> shift{};
    /// Lees-Edwards: the velocity of each image relative to the box [m/s] and its norm (zero
    /// without shear); a pair adds vshift[image] to its second body's velocity.
    std::array<Vec, n_images> vshift{};
    std::array<double, n_images> vshift_norm{};
    /// Lees-Edwards: pairs across the sheared faces are listed within this much more [m], and
    /// the lists hold until the image offset has moved this far since the build.
    double shear_margin = 0.0;
    /// The image offset and the box height at the last build [m] (see Periodic::offset).
    double built_offset = 0.0, built_height = 0.0;
    /// Whether image `image` lies across the sheared (gradient) faces.
    bool crosses(int image) const {
        constexpr int place = Dim == 3 ? 9 : 3;  // 3^gradient
        return periodic_.shear && (image / place) % 3 != 0;
    }
    /// The box changed (a Lees-Edwards offset or a box height, every step): the image shifts
    /// follow; the lists stay (a build reads the box as it is then).
    void set_box(const Periodic<Dim>& p) {
        periodic_ = p;
        set_shifts();
    }
    /// Whether the images across the sheared faces have moved by more than the margin since
    /// the last build (the offset, and the box height under a pressure control).
    bool offset_expired() const {
        constexpr int g = Periodic<Dim>::gradient;
        return periodic_.shear &&
               std::abs(periodic_.offset - built_offset) + std::abs(periodic_.length(g) - built_height) > shear_margin;
    }

    /// Blocks (see the header): bodies [block_body_first[k], block_body_first[k+1]), their pairs
    /// [block_pair_first[k], ...) and wall contacts [block_wall_first[k], ...), and the boundary
    /// slots they receive [block_slot_first[k], ...), in increasing pair order, slot_body[s]
    /// being the receiving body.
    std::vector<int> block_body_first, block_pair_first, block_wall_first, block_slot_first, slot_body;
    int n_blocks() const { return static_cast<int>(block_body_first.size()) - 1; }

    /// Periodic axes: the grid spans the box there and wraps.
    void set_periodic(const Periodic<Dim>& p) {
        periodic_ = p;
        invalidate();
    }

    /// Forces a rebuild at the next force pass (bodies were added).
    void invalidate() {
        built_x_.clear();
        stale_ = 1;
    }

    /// Spheres were renumbered (bodies removed): new_index[old] is the new index or -1. Listed
    /// pairs keep their springs under the new numbering until the rebuild that follows.
    /// A pair whose spheres change order swaps them and negates its springs (a spring is the
    /// second sphere's tangential displacement relative to the first).
    void remap(const std::vector<int>& new_index) {
        fold_extras();
        pair_first_valid_ = false;
        const bool two = !pair_xi2.empty();
        std::size_t o = 0;
        for (std::size_t m = 0; m < pairs.size(); ++m) {
            const auto p = pairs[m];
            const int i = new_index[p.i], j = new_index[p.j];
            if (i < 0 || j < 0) continue;
            pairs[o] = p;
            if (two) pair_xi2[o] = pair_xi2[m];
            if (i < j) {
                pairs[o].i = i, pairs[o].j = j;
            } else {
                pairs[o].i = j, pairs[o].j = i, pairs[o].xi = -p.xi;
                if (two) pair_xi2[o] = -pair_xi2[o];
            }
            ++o;
        }
        pairs.resize(o);
        auto less = [](const auto& p, const auto& q) { return p.i < q.i || (p.i == q.i && p.j < q.j); };
        if (two) {
            pair_xi2.resize(o);
            sort_with_xi2(less);
        } else {
            std::sort(pairs.begin(), pairs.end(), less);
        }
        o = 0;
        for (const auto& w : wall_contacts)
            if (new_index[w.sphere] >= 0) wall_contacts[o++] = {new_index[w.sphere], w.wall, w.xi, w.xi2};
        wall_contacts.resize(o);
        std::sort(wall_contacts.begin(), wall_contacts.end(), [](const auto& p, const auto& q) {
            return p.sphere < q.sphere || (p.sphere == q.sphere && p.wall < q.wall);
        });
        invalidate();
    }

    /// The lists and their reference positions, for checkpoints (restoring them makes the next
    /// rebuilds happen at the same steps, so a restart is bit for bit).
    // Records are written field by field: their padding bytes are not state (2D: the two ints
    // before a 16-byte aligned vector) and must not make equal states differ.
    template <class Out>
    void save(Out& out) const {
        save_lists(out, pairs, pair_xi2, wall_contacts);
        save_lists(out, extra_pairs, extra_xi2, extra_walls);
        out.put(n_built_spheres_);
        out.put(built_x_);
        out.put(built_a_);
        out.put(reach_);
        out.put(half_skin_);
        out.put(block_body_first), out.put(block_pair_first), out.put(block_wall_first);
        out.put(block_slot_first), out.put(slot_body);
        out.put(n_builds);
        out.put(stale_);
    }
    /// `with_extras`: the state was written with the lists of added bodies (format 3 on);
    /// `with_skins`: with the per-body half skins (format 4; before, every one was skin / 2).
    template <class In>
    void load(In& in) {
        load_lists(in, pairs, pair_xi2, wall_contacts);
        pair_first_valid_ = false;
        extra_pairs.clear(), extra_xi2.clear(), extra_walls.clear();
        load_lists(in, extra_pairs, extra_xi2, extra_walls);
        extra_xi2.resize(extra_pairs.size(), Vec::Zero());
        in.get(n_built_spheres_);
        grid_valid_ = false;  // the cell grid is not state: additions scan linearly until the next build
        in.get(built_x_);
        in.get(built_a_);
        in.get(reach_);
        in.get(half_skin_);
        if (half_skin_.size() != reach_.size()) throw std::runtime_error("state has a bad list of skins");
        if (!built_x_.empty() && built_x_.size() != reach_.size())  // (the lists are current only then)
            throw std::runtime_error("state has bad build positions");
        half_skin2_.resize(half_skin_.size());
        half_skin_max_ = 0.5 * skin;
        for (std::size_t k = 0; k < half_skin_.size(); ++k) {
            if (!(half_skin_[k] >= 0.0) || !std::isfinite(half_skin_[k])) throw std::runtime_error("state has a bad skin");
            half_skin2_[k] = half_skin_[k] * half_skin_[k];
            half_skin_max_ = std::max(half_skin_max_, half_skin_[k]);
        }
        in.get(block_body_first), in.get(block_pair_first), in.get(block_wall_first);
        in.get(block_slot_first), in.get(slot_body);
        in.get(n_builds);
        in.get(stale_);
        for (const auto& p : pairs)
            if (p.image < 0 || p.image >= n_images) throw std::runtime_error("state has a bad pair image");
        for (const auto& p : extra_pairs)
            if (p.image != 0) throw std::runtime_error("state has a bad pair image");
        set_shifts();
    }

    /// Whether some sphere's centre lies closer to x than reach + its radius (the insertion
    /// test). Valid while the lists are current (every sphere within skin/2 of where the last
    /// build binned it): the last build's grid then finds exactly the spheres a full scan
    /// would; else every sphere is tested.
    bool any_sphere_within(const Bodies<Dim>& b, const Vec& x, double reach) {
        auto hit = [&](int k) {
            const double d = reach + b.sphere_r[k];
            return (b.sphere_x[k] - x).squaredNorm() < d * d;
        };
        int k0 = 0;
        if (grid_valid_ && !stale_ && n_built_spheres_ >= 0 && static_cast<int>(built_x_.size()) == b.n_bodies()) {
            gather_near(x, reach);
            for (int k : found_)
                if (hit(k)) return true;
            k0 = n_built_spheres_;  // and the spheres added since, one by one
        }
        for (int k = k0; k < b.n_spheres(); ++k)
            if (hit(k)) return true;
        return false;
    }

    /// Body k was just added (the last body). Without periodic axes, and when the lists are
    /// otherwise current, its contacts are found now and kept with the extras (the lists stay
    /// valid: no rebuild for each poured rod); else the next force pass rebuilds.
    /// A sphere that was in the last build may have moved skin/2 since, and may move skin/2
    /// back before the next, while the new one moves skin/2: so a new pair is listed within
    /// 1.5 skin, not one. The pairs found are the same whether the cell grid of the last build
    /// is at hand or not (after a restart every sphere is tested), so a restarted run lists what
    /// the uninterrupted one did.
    void add_body(const Bodies<Dim>& b, int k, const std::vector<Wall<Dim>>& walls, double t) {
        if (periodic_.any || stale_ || n_built_spheres_ < 0 || static_cast<int>(built_x_.size()) != k ||
            k + 1 != b.n_bodies()) {
            invalidate();
            return;
        }
        built_x_.push_back(b.x[k]);
        built_a_.push_back(b.a[k]);
        double reach = 0.0;
        for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s)
            reach = std::max(reach, std::abs(b.sphere_offset[s]) + b.sphere_half_length[s]);
        reach_.push_back(reach);
        const double sigma_k = 0.5 * skin;  // (a new body's skin is the base one)
        half_skin_.push_back(sigma_k);
        half_skin2_.push_back(sigma_k * sigma_k);
        // A built body j may have moved its half skin sigma_j since and may move sigma_j back.
        const double margin = 2.0 * half_skin_max_ + sigma_k;
        for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s) {
            const Vec& x = b.sphere_x[s];
            const double bound_s = b.sphere_r[s] + b.sphere_half_length[s];
            auto consider = [&](int j) {
                const int bj = b.sphere_body[j];
                if (bj == k || (b.fixed[k] && b.fixed[bj])) return;
                const double cut = bound_s + b.sphere_r[j] + b.sphere_half_length[j] + (2.0 * half_skin_[bj] + sigma_k);
                if ((b.sphere_x[j] - x).squaredNorm() < cut * cut)
                    extra_pairs.push_back({j, s, Vec::Zero(), bj, k, 0, -1}), extra_xi2.push_back(Vec::Zero());
            };
            if (grid_valid_) {
                // Spheres of the last build, from the cells around x, in increasing index like
                // the scan.
                gather_near(x, bound_s + margin);
                std::sort(found_.begin(), found_.end());
                for (int j : found_) consider(j);
            } else {
                for (int j = 0; j < n_built_spheres_; ++j) consider(j);
            }
            for (int j = n_built_spheres_; j < b.first_sphere[k]; ++j) consider(j);  // added since
            if (b.fixed[k]) continue;  // fixed bodies meet no wall (as in build_walls)
            for (const auto& w : walls)
                if (wall_listed(b, s, w, t)) extra_walls.push_back({s, w.id, Vec::Zero(), Vec::Zero()});
        }
    }

    /// Whether the lists are out of date whatever the motion (bodies added or removed).
    bool stale(const Bodies<Dim>& b) const { return stale_ || built_x_.size() != b.x.size(); }
    /// How far the spheres of mobile body k can have moved since the last build [m] (a bound:
    /// a rod's ends move further than its centre when it turns). Valid when !stale(b).
    double moved(const Bodies<Dim>& b, int k) const {
        const Vec dx = b.x[k] - built_x_[k];
        if (reach_[k] == 0.0) return dx.squaredNorm();  // squared, compared against the squared limit
        // A point at offset o along the axis moved by dx + o da; its length is convex in o, so
        // the furthest moved point of the body is one of the two ends o = +-reach.
        const Vec da = reach_[k] * (b.a[k] - built_a_[k]);
        return std::max((dx + da).squaredNorm(), (dx - da).squaredNorm());
    }
    /// How far the squared bound of moved() is beyond body k's half skin [m^2]: positive when
    /// the lists may miss a pair of it. Valid when !stale(b).
    double excess(const Bodies<Dim>& b, int k) const { return moved(b, k) - half_skin2_[k]; }
    /// Whether some body has moved by more than its half skin since the last build.
    bool needs_rebuild(const Bodies<Dim>& b) const {
        if (stale(b)) return true;
        for (int k : b.mobile)
            if (excess(b, k) > 0.0) return true;
        return false;
    }
    /// Half skin of body k at the last build [m]: it may move this far before a rebuild, and
    /// its pairs were listed within the sum of the two bodies' half skins.
    double half_skin(int k) const { return half_skin_[k]; }
    /// Spheres at least this many: the pair search runs on the thread team (same result).
    int parallel_spheres = 8192;
    /// Pair search by whole rods (see build_pairs): -1 when the scene is mostly rods (at least
    /// two spheres per body on average) and has no periodic axis, 0 never, 1 whenever there
    /// is no periodic axis. Same pairs, in the same order, either way.
    int rod_search = -1;
    /// Whether the last build searched by rods.
    bool searched_by_rods() const { return by_rods_; }

  private:
    /// Threads for a build over n spheres (one below parallel_spheres), and this thread's number.
    int team_size(int n) const {
#ifdef _OPENMP
        if (n >= parallel_spheres) return omp_get_max_threads();
#endif
        return 1;
    }
    /// Where each thread's run starts in the joined list (offset[0] = 0), and its length.
    template <class T>
    static long join_offsets(const std::vector<std::vector<T>>& runs, std::vector<long>& offset) {
        for (std::size_t u = 0; u < runs.size(); ++u) offset[u + 1] = offset[u] + static_cast<long>(runs[u].size());
        return offset[runs.size()];
    }
    static int thread_id() {
#ifdef _OPENMP
        return omp_get_thread_num();
#else
        return 0;
#endif
    }

  public:

    /// Builds the lists from the bodies as they are (wrapped into the periodic box).
    void build(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
        fold_extras();
        ++n_builds;
        stale_ = 0;
        set_shifts();
        built_offset = periodic_.offset, built_height = periodic_.length(Periodic<Dim>::gradient);
        built_x_ = b.x;
        built_a_ = b.a;
        reach_.assign(b.n_bodies(), 0.0);
        for (int k = 0; k < b.n_bodies(); ++k)
            for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s)
                reach_[k] = std::max(reach_[k], std::abs(b.sphere_offset[s]) + b.sphere_half_length[s]);
        set_half_skins(b);
        build_pairs(b);
        build_walls(b, walls, t);
        build_blocks(b, walls);
        n_built_spheres_ = b.n_spheres();
    }

  private:
    Periodic<Dim> periodic_;
    int n_built_spheres_ = -1;  ///< spheres at the last build (-1: none, or not known)
    bool grid_valid_ = false;   ///< cell_start_ / cells_ hold the last build's grid
    Vec grid_lo_ = Vec::Zero();
    std::array<double, Dim> grid_size_{};
    std::array<long, Dim> grid_dims_{};
    double bound_max_ = 0.0;
    std::vector<int> found_;
    std::vector<PairContact<Dim>> merged_;
    struct WithXi2 {
        PairContact<Dim> p;
        Vec xi2;
    };
    std::vector<WithXi2> with_xi2_;
    /// Sorts the pairs and their second springs together (pair_xi2 the size of pairs).
    template <class Less>
    void sort_with_xi2(Less less) {
        with_xi2_.resize(pairs.size());
        for (std::size_t m = 0; m < pairs.size(); ++m) with_xi2_[m] = {pairs[m], pair_xi2[m]};
        std::sort(with_xi2_.begin(), with_xi2_.end(), [&](const WithXi2& a, const WithXi2& b) { return less(a.p, b.p); });
        for (std::size_t m = 0; m < pairs.size(); ++m) pairs[m] = with_xi2_[m].p, pair_xi2[m] = with_xi2_[m].xi2;
    }

    /// Per-body half skins sigma_k for the build about to run: a pair is listed when its gap is
    /// below sigma_i + sigma_j, and the lists hold until some body has moved its own sigma. With
    /// one skin for all, the fastest few bodies (rods falling free below a silo's outlet) set
    /// off every rebuild while the bed has hardly moved; so each body's sigma is scaled with its
    /// speed at the build, u_k = |v_k| + |w_k| reach_k: sigma_k = skin/2 clamp(u_k / u_ref, 1, G)
    /// with u_ref = max(u_q, u_max / G), u_q the speed that a fraction skin_quantile of the
    /// mobile bodies does not exceed and G = skin_growth. Then every body takes about
    /// (skin/2) / u_ref to use its sigma, up to G times longer than the fastest one's skin/2
    /// took, and only the fastest tenth list more pairs. A mere estimate (the speeds change),
    /// never a correctness matter: the rebuild test is each body's own sigma. Deterministic (a
    /// selection over the speeds, on one thread). skin_growth = 1: every sigma is skin/2, and
    /// the lists and rebuilds are those of the classic uniform skin, bit for bit.
    void set_half_skins(const Bodies<Dim>& b) {
        const int nb = b.n_bodies();
        const double base = 0.5 * skin;
        half_skin_.assign(nb, base);
        half_skin_max_ = base;
        double growth = skin_growth;
        if (growth > 1.0 && periodic_.any) {
            // The periodic grid needs 3 cells per axis of at least 2 r_max + 2 sigma_max.
            double r_max = 0.0, l_min = std::numeric_limits<double>::infinity();
            for (int k = 0; k < b.n_spheres(); ++k) r_max = std::max(r_max, b.sphere_r[k] + b.sphere_half_length[k]);
            for (int a = 0; a < Dim; ++a)
                if (periodic_.axis[a]) l_min = std::min(l_min, periodic_.length(a));
            growth = std::min(growth, (l_min / 3.0 * (1.0 - 1e-9) - 2.0 * r_max) / skin);
        }
        if (growth > 1.0 && !b.mobile.empty() && base > 0.0) {
            // Crowded bodies keep skin/2: in a dense flow a grown skin would list many more
            // pairs (a shell of width 2 sigma holds ~(1 + 2 sigma/d)^3 times the neighbours),
            // while a body in free flight has few around it. Crowded: more than crowd_limit
            // partners per sphere within a skin now, counted in the lists of the last build
            // (which hold every such pair of a body that has not moved far since; with the
            // periodic images of that build, so a body wrapped since may be counted short: a
            // matter of cost only, like every choice of sigma).
            auto& n_close = n_close_;
            n_close.assign(nb, 0);
            for (const auto& p : pairs)
                if (within(b, p, skin)) ++n_close[p.bi], ++n_close[p.bj];
            auto speed = [&](int k) { return b.v[k].norm() + std::sqrt(Space<Dim>::dot(b.w[k], b.w[k])) * reach_[k]; };
            auto& u = speed_scratch_;
            u.resize(b.mobile.size());
            double u_sum = 0.0;  // (finite iff every speed is: the selection needs numbers)
            for (std::size_t m = 0; m < b.mobile.size(); ++m) u[m] = speed(b.mobile[m]), u_sum += u[m];
            const auto q = static_cast<std::ptrdiff_t>(skin_quantile * static_cast<double>(u.size() - 1));
            double u_ref = 0.0;
            if (std::isfinite(u_sum)) {
                const double u_max = *std::max_element(u.begin(), u.end());
                std::nth_element(u.begin(), u.begin() + q, u.end());
                u_ref = std::max(u[q], u_max / growth);
            }
            if (u_ref > 0.0)
                for (int k : b.mobile) {
                    if (n_close[k] > crowd_limit * b.n_spheres_of(k)) continue;
                    const double sigma = base * std::clamp(speed(k) / u_ref, 1.0, growth);
                    half_skin_[k] = sigma;
                    half_skin_max_ = std::max(half_skin_max_, sigma);
                }
        }
        half_skin2_.resize(nb);
        for (int k = 0; k < nb; ++k) half_skin2_[k] = half_skin_[k] * half_skin_[k];
    }

    /// Whether sphere k and wall w make a listed contact: the wall is in place and the sphere
    /// (its bounding sphere, for a capsule) within twice its body's half skin of it (walls
    /// stand still, so once would do; twice keeps the lists of a uniform skin).
    bool wall_listed(const Bodies<Dim>& b, int k, const Wall<Dim>& w, double t) const {
        if (!w.active(t)) return false;
        Vec nrm;
        return w.overlap(b.sphere_x[k], b.sphere_r[k] + b.sphere_half_length[k], nrm) > -2.0 * half_skin_[b.sphere_body[k]];
    }

    /// The spheres of the last build that may now lie within `reach` + their own bound of x,
    /// into found_ (binned where they were at the build, at most a half skin from where they are).
    void gather_near(const Vec& x, double reach) {
        found_.clear();
        const double R = reach + bound_max_ + half_skin_max_;
        std::array<long, Dim> c0{}, c1{};
        for (int a = 0; a < Dim; ++a) {
            c0[a] = std::clamp(static_cast<long>(std::floor((x[a] - R - grid_lo_[a]) / grid_size_[a])), 0L, grid_dims_[a] - 1);
            c1[a] = std::clamp(static_cast<long>(std::floor((x[a] + R - grid_lo_[a]) / grid_size_[a])), 0L, grid_dims_[a] - 1);
        }
        std::array<long, Dim> c = c0;
        for (;;) {
            long idx = 0;
            for (int a = Dim - 1; a >= 0; --a) idx = idx * grid_dims_[a] + c[a];
            for (int m = cell_start_[idx]; m < cell_start_[idx + 1]; ++m) found_.push_back(cells_[m].sphere);
            int a = 0;
            while (a < Dim && c[a] == c1[a]) c[a] = c0[a], ++a;
            if (a == Dim) break;
            ++c[a];
        }
    }

    /// Moves the extras into the main lists, in their orders (pairs by (i, j), wall contacts by
    /// (sphere, wall): the added spheres come last), so that a build carries their springs.
    void fold_extras() {
        if (!extra_pairs.empty()) {
            auto less = [](const auto& p, const auto& q) { return p.i < q.i || (p.i == q.i && p.j < q.j); };
            const bool two = !pair_xi2.empty() || std::any_of(extra_xi2.begin(), extra_xi2.end(),
                                                              [](const Vec& x) { return x.squaredNorm() != 0.0; });
            if (two) {
                // (Rare: capsules poured in.) The second springs travel with their pairs; every
                // (i, j) is listed once (an extra pairs an added sphere), so one sort gives the
                // order of the merge below.
                pair_xi2.resize(pairs.size(), Vec::Zero());
                pairs.insert(pairs.end(), extra_pairs.begin(), extra_pairs.end());
                pair_xi2.insert(pair_xi2.end(), extra_xi2.begin(), extra_xi2.end());
                sort_with_xi2(less);
            } else {
                std::stable_sort(extra_pairs.begin(), extra_pairs.end(), less);
                merged_.resize(pairs.size() + extra_pairs.size());
                std::merge(pairs.begin(), pairs.end(), extra_pairs.begin(), extra_pairs.end(), merged_.begin(), less);
                pairs.swap(merged_);
            }
            extra_pairs.clear();
            extra_xi2.clear();
            pair_first_valid_ = false;
        }
        wall_contacts.insert(wall_contacts.end(), extra_walls.begin(), extra_walls.end());
        extra_walls.clear();
        grid_valid_ = false;
    }

    template <class Out>
    static void save_lists(Out& out, const std::vector<PairContact<Dim>>& ps, const std::vector<Vec>& xi2,
                           const std::vector<WallContact<Dim>>& ws) {
        // (The format keeps a second spring per pair, zero where none is held.)
        out.put(static_cast<std::uint64_t>(ps.size()));
        for (std::size_t m = 0; m < ps.size(); ++m) {
            const auto& p = ps[m];
            out.put(p.i), out.put(p.j), out.put(p.xi), out.put(xi2.empty() ? Vec(Vec::Zero()) : xi2[m]), out.put(p.bi),
                out.put(p.bj), out.put(p.image), out.put(p.slot);
        }
        out.put(static_cast<std::uint64_t>(ws.size()));
        for (const auto& w : ws) out.put(w.sphere), out.put(w.wall), out.put(w.xi), out.put(w.xi2);
    }
    template <class In>
    static void load_lists(In& in, std::vector<PairContact<Dim>>& ps, std::vector<Vec>& xi2,
                           std::vector<WallContact<Dim>>& ws) {
        // Counts against the bytes left, before any allocation (a product could wrap).
        auto count = [&](std::size_t record) {
            std::uint64_t n = 0;
            in.get(n);
            if (n > (in.bytes.size() - in.pos) / record) throw std::runtime_error("checkpoint is truncated or corrupt");
            return n;
        };
        std::uint64_t n = count(6 * sizeof(int) + 2 * sizeof(Vec));
        ps.resize(n);
        xi2.resize(n);
        bool any = false;
        for (std::size_t m = 0; m < n; ++m) {
            auto& p = ps[m];
            in.get(p.i), in.get(p.j), in.get(p.xi), in.get(xi2[m]), in.get(p.bi), in.get(p.bj), in.get(p.image),
                in.get(p.slot);
            any = any || xi2[m].squaredNorm() != 0.0;
        }
        if (!any) xi2.clear();
        n = count(2 * sizeof(int) + 2 * sizeof(Vec));
        ws.resize(n);
        for (auto& w : ws) in.get(w.sphere), in.get(w.wall), in.get(w.xi), in.get(w.xi2);
    }
    char stale_ = 1;
    std::vector<Vec> built_x_, built_a_;  ///< per body at the last build
    std::vector<double> reach_;          ///< per body: furthest sphere point from the axis centre [m]
    std::vector<double> half_skin_;      ///< per body: how far it may move before a rebuild [m]
    std::vector<double> half_skin2_;     ///< their squares [m^2]
    double half_skin_max_ = 0.0;         ///< the largest (at least skin / 2) [m]
    std::vector<double> speed_scratch_;
    std::vector<int> n_close_;
    static constexpr int crowd_limit = 4;
    std::vector<int> cell_start_, cell_items_, sphere_cell_, body_block_, fill_;
    std::vector<long> load_;
    std::vector<Vec> wrapped_;
    struct Cell {
        Vec x;         ///< sphere centre (not wrapped: images are found from it) [m]
        double bound;  ///< radius plus capsule half length [m]
        double sigma;  ///< its body's half skin [m]
        int sphere, body;
    };
    std::vector<Cell> cells_;  ///< the spheres in cell order
    std::vector<PairContact<Dim>> old_pairs_;
    std::vector<Vec> old_xi2_;
    /// A pair found by the search, before it becomes a PairContact (12 bytes: cheap to sort).
    struct Found {
        int i, j, image;
    };
    std::vector<std::vector<Found>> thread_found_;
    std::vector<long> thread_offset_;
    std::vector<int> old_first_;  ///< CSR of old_pairs_ by i
    std::vector<WallContact<Dim>> old_walls_;
    std::vector<std::vector<WallContact<Dim>>> thread_walls_;
    std::vector<long> thread_wall_offset_;
    std::vector<Vec> thread_lo_, thread_hi_;
    std::vector<double> thread_r_;
    /// pair_first_[i]: where the pairs of first sphere i begin in `pairs` (valid after a build
    /// until the list is changed otherwise), so the next build need not count them.
    std::vector<int> pair_first_;
    bool pair_first_valid_ = false;
    std::vector<std::vector<int>> thread_near_;
    /// The rod search (search_rods): a body's centre, unit axis, furthest sphere centre from
    /// it along the axis E [m], sphere bound (radius plus capsule half length) [m], spheres
    /// [first, first + N) spaced 1 / inv_s [m] apart.
    struct Rod {
        Vec x, a;
        double E, bound, inv_s;
        double sigma;  ///< half skin [m]
        double scale;  ///< largest |coordinate| of the centre plus E [m]: the rounding slack's scale
        int first, N;
        char fixed;
    };
    /// What the centre test reads, in cell order: R = E + bound [m].
    struct RodKey {
        Vec x;
        double R, sigma;
        int body;
        char fixed;
    };
    /// A rod near the one searched, and the range of the searched rod's spheres [i0, i1] that
    /// come near its axis.
    struct Near {
        int body, i0, i1;
    };
    bool by_rods_ = false;
    bool any_capsule_ = false;  ///< some sphere has a core segment (at the last build)
    std::vector<Rod> rods_;  ///< by body
    std::vector<RodKey> rod_keys_;
    std::vector<int> rod_cell_start_, rod_cell_;
    Vec rod_lo_ = Vec::Zero();
    double rod_h_ = 0.0;
    static constexpr long rod_cell_depth = 2;
    std::array<long, Dim> rod_dims_{};
    std::vector<std::vector<Near>> rod_near_;

    void set_shifts() {
        for (int c = 0; c < n_images; ++c) {
            int code = c;
            Vec s = Vec::Zero(), u = Vec::Zero();
            for (int a = 0; a < Dim; ++a, code /= 3) {
                const int o = code % 3;  // 0: none, 1: +L, 2: -L
                if (o && periodic_.axis[a]) s[a] = o == 1 ? periodic_.length(a) : -periodic_.length(a);
                if (o && periodic_.shear && a == Periodic<Dim>::gradient) {
                    // The image one box up is displaced by the offset and moves with the shear.
                    const double up = o == 1 ? 1.0 : -1.0;
                    s[Periodic<Dim>::flow] += up * periodic_.offset;
                    u[Periodic<Dim>::flow] = up * periodic_.image_speed();
                }
            }
            shift[c] = s;
            vshift[c] = u;
            vshift_norm[c] = u.norm();
        }
    }
    /// Whether listed pair p's spheres (their bounding spheres, for capsules) are now closer than
    /// their bounds plus `extra` [m] (0: touching), in the image of the build.
    bool within(const Bodies<Dim>& b, const PairContact<Dim>& p, double extra) const {
        const double cut = b.sphere_r[p.i] + b.sphere_half_length[p.i] + b.sphere_r[p.j] + b.sphere_half_length[p.j] + extra;
        return (b.sphere_x[p.j] + shift[p.image] - b.sphere_x[p.i]).squaredNorm() < cut * cut;
    }
    /// The image of x_j nearest x_i: its code in shift[].
    int image_of(const Vec& xi, const Vec& xj) const {
        if (!periodic_.any) return 0;
        if (periodic_.shear) return sheared_image_of(xi, xj);
        int code = 0, place = 1;
        for (int a = 0; a < Dim; ++a, place *= 3) {
            if (!periodic_.axis[a]) continue;
            const double d = xj[a] - xi[a], l = periodic_.length(a);
            if (d > 0.5 * l) code += 2 * place;        // j is one box up: shift it down
            else if (d < -0.5 * l) code += 1 * place;  // one box down: shift it up
        }
        return code;
    }
    /// Lees-Edwards: the gradient axis first, whose image shifts x by the offset.
    int sheared_image_of(const Vec& xi, const Vec& xj) const {
        constexpr int g = Periodic<Dim>::gradient, f = Periodic<Dim>::flow;
        int code = 0, place = 1;
        double dx = 0.0;
        for (int a = 0; a < g; ++a) place *= 3;
        const double dg = xj[g] - xi[g], lg = periodic_.length(g);
        if (dg > 0.5 * lg) code += 2 * place, dx = -periodic_.offset;
        else if (dg < -0.5 * lg) code += place, dx = periodic_.offset;
        place = 1;
        for (int a = 0; a < g; ++a, place *= 3) {
            if (!periodic_.axis[a]) continue;
            const double d = xj[a] - xi[a] + (a == f ? dx : 0.0), l = periodic_.length(a);
            if (d > 0.5 * l) code += 2 * place;
            else if (d < -0.5 * l) code += 1 * place;
        }
        return code;
    }

    void build_blocks(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls) {
        const int nb = b.n_bodies();
        // Work per body, then cut into blocks of about equal work, as many as there are runs of
        // block_contacts contacts (small scenes stay in one block and run without a thread team).
        // A listed pair costs its distance test every step; one that touches costs the whole
        // contact too, about ten times more (silo profile): weigh by what touches now, so the
        // dense bottom of a pile is not one thread's share; wall contacts likewise (weighing
        // them all as half touching gave the first thread, which holds the silo floor's rods,
        // 30 % vs 24 % of the pass's samples). Deterministic: positions only.
        constexpr long touch_weight = 8;
        auto& load = load_;  // members, so a rebuild allocates nothing once the sizes settle
        load.assign(nb + 1, 0);
        long total = 0;
        for (const auto& p : pairs) {
            const long w = 1 + touch_weight * within(b, p, 0.0);
            load[p.bi] += w, total += w;
        }
        for (const auto& w : wall_contacts) {
            Vec n;
            const double r = b.sphere_r[w.sphere] + b.sphere_half_length[w.sphere];
            const long wt = 1 + touch_weight * (walls[w.wall].overlap(b.sphere_x[w.sphere], r, n) > 0.0);
            load[b.sphere_body[w.sphere]] += wt, total += wt;
        }
        const long count = static_cast<long>(pairs.size() + wall_contacts.size());
        // A multiple of 4 once there are several, so that a static share over 2 or 4 threads
        // (the slot loop; the contact loop beyond 2 threads) is even: 15 blocks on 2 threads
        // gave one of them 8/7 of the other's.
        long blocks = std::clamp(count / std::max(block_contacts, 1L), 1L, 64L);
        if (blocks > 1) blocks = (blocks + 3) / 4 * 4;
        const long target = (total + blocks - 1) / blocks;
        block_body_first.assign(1, 0);
        long acc = 0;
        for (int k = 0; k < nb; ++k) {
            acc += load[k];
            if (acc >= target && k + 1 < nb && static_cast<long>(block_body_first.size()) < blocks) {
                block_body_first.push_back(k + 1);
                acc = 0;
            }
        }
        block_body_first.push_back(nb);
        const int nbl = n_blocks();
        body_block_.resize(nb);
        for (int k = 0; k < nbl; ++k)
            for (int q = block_body_first[k]; q < block_body_first[k + 1]; ++q) body_block_[q] = k;
        block_pair_first.assign(nbl + 1, 0);
        block_wall_first.assign(nbl + 1, 0);
        block_slot_first.assign(nbl + 1, 0);
        for (const auto& p : pairs) {
            ++block_pair_first[body_block_[p.bi] + 1];
            if (body_block_[p.bj] != body_block_[p.bi]) ++block_slot_first[body_block_[p.bj] + 1];
        }
        for (const auto& w : wall_contacts) ++block_wall_first[body_block_[b.sphere_body[w.sphere]] + 1];
        for (int k = 0; k < nbl; ++k) {
            block_pair_first[k + 1] += block_pair_first[k];
            block_wall_first[k + 1] += block_wall_first[k];
            block_slot_first[k + 1] += block_slot_first[k];
        }
        slot_body.resize(block_slot_first[nbl]);
        auto& fill = fill_;
        fill.assign(block_slot_first.begin(), block_slot_first.end() - 1);
        for (std::size_t m = 0; m < pairs.size(); ++m) {
            auto& p = pairs[m];
            p.slot = -1;
            if (body_block_[p.bj] != body_block_[p.bi]) {
                p.slot = fill[body_block_[p.bj]]++;
                slot_body[p.slot] = p.bj;
            }
        }
    }

    void build_pairs(const Bodies<Dim>& b) {
        const int n = b.n_spheres();
        // pairs keeps the size of the list before last: the join below resizes it, and only
        // the elements beyond that are constructed (each element is then written whole).
        old_pairs_.swap(pairs);
        old_xi2_.swap(pair_xi2);
        pair_xi2.clear();
        const int n_threads = team_size(n);
        // Where each first sphere's pairs begin in the old list: kept from the build that wrote
        // it, else counted (a pass over the whole old list).
        if (pair_first_valid_ && static_cast<int>(pair_first_.size()) == n + 1 &&
            pair_first_[n] == static_cast<long>(old_pairs_.size())) {
            old_first_.swap(pair_first_);
        } else {
            old_first_.assign(n + 1, 0);
            for (const auto& p : old_pairs_)
                if (p.i < n) ++old_first_[p.i + 1];
            for (int k = 0; k < n; ++k) old_first_[k + 1] += old_first_[k];
        }
        pair_first_valid_ = false;
        if (b.n_bodies() < 2 || b.mobile.empty()) {  // nothing can pair: no grid at all
            pairs.clear();
            return;
        }

        // Positions binned: wrapped into the box along periodic axes (a rod's spheres may stick
        // out of it). Per-thread bounds, joined in thread order (min/max: exact in any order).
        wrapped_.resize(n);
        thread_lo_.assign(n_threads, Vec::Constant(std::numeric_limits<double>::infinity()));
        thread_hi_.assign(n_threads, Vec::Constant(-std::numeric_limits<double>::infinity()));
        thread_r_.assign(n_threads, 0.0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
        {
            const int t = thread_id();
            Vec lo_t = thread_lo_[t], hi_t = thread_hi_[t];
            double r_t = 0.0;
            const int k0 = static_cast<int>(static_cast<long>(n) * t / n_threads);
            const int k1 = static_cast<int>(static_cast<long>(n) * (t + 1) / n_threads);
            for (int k = k0; k < k1; ++k) {
                wrapped_[k] = b.sphere_x[k];
                periodic_.wrap(wrapped_[k]);
                lo_t = lo_t.cwiseMin(wrapped_[k]);
                hi_t = hi_t.cwiseMax(wrapped_[k]);
                r_t = std::max(r_t, b.sphere_r[k] + b.sphere_half_length[k]);
            }
            thread_lo_[t] = lo_t, thread_hi_[t] = hi_t, thread_r_[t] = r_t;
        }
        Vec lo = thread_lo_[0], hi = thread_hi_[0];
        double r_max = 0.0;
        for (int t = 0; t < n_threads; ++t) {
            lo = lo.cwiseMin(thread_lo_[t]);
            hi = hi.cwiseMax(thread_hi_[t]);
            r_max = std::max(r_max, thread_r_[t]);
        }
        for (int a = 0; a < Dim; ++a)
            if (periodic_.axis[a]) lo[a] = periodic_.lo[a], hi[a] = periodic_.hi[a];
        double h = 2.0 * r_max + 2.0 * half_skin_max_;
        std::array<long, Dim> dims{};
        std::array<double, Dim> size{};  // cell size per axis (periodic axes: the box divided evenly)
        for (;;) {
            double total = 1.0;  // (a product of longs could wrap for a spread-out scene)
            for (int a = 0; a < Dim; ++a) {
                if (periodic_.axis[a]) {
                    dims[a] = static_cast<long>(periodic_.length(a) / h);
                    if (dims[a] < 3) {
                        pairs.clear();
                        throw std::runtime_error("periodic box shorter than 3 neighbour cells along an axis");
                    }
                    size[a] = periodic_.length(a) / dims[a];
                } else {
                    dims[a] = detail::cells_along(hi[a] - lo[a], h);
                    size[a] = h;
                }
                total *= static_cast<double>(dims[a]);
            }
            if (total <= 4.0 * n + 64) break;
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
        grid_lo_ = lo, grid_size_ = size, grid_dims_ = dims, bound_max_ = r_max;
        grid_valid_ = !periodic_.any;
        cell_start_.assign(n_cells + 1, 0);
        sphere_cell_.resize(n);
#pragma omp parallel for num_threads(n_threads) schedule(static) if (n_threads > 1)
        for (int k = 0; k < n; ++k) {
            std::array<long, Dim> c{};
            sphere_cell_[k] = static_cast<int>(cell_of(wrapped_[k], c));
        }
        for (int k = 0; k < n; ++k) {
            ++cell_start_[sphere_cell_[k] + 1];
        }
        for (long k = 0; k < n_cells; ++k) cell_start_[k + 1] += cell_start_[k];
        cell_items_.resize(n);
        fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
        for (int k = 0; k < n; ++k) cell_items_[fill_[sphere_cell_[k]]++] = k;
        // What the search reads of a candidate, in cell order: one contiguous run per cell.
        cells_.resize(n);
#pragma omp parallel for num_threads(n_threads) schedule(static) if (n_threads > 1)
        for (int m = 0; m < n; ++m) {
            const int k = cell_items_[m];
            cells_[m] = {b.sphere_x[k], b.sphere_r[k] + b.sphere_half_length[k], half_skin_[b.sphere_body[k]], k,
                         b.sphere_body[k]};
        }
        // Each thread lists the pairs of a contiguous range of first spheres; the ranges are
        // joined in order, so the list does not depend on the number of threads.
        pair_first_.resize(n + 1);
        any_capsule_ = std::any_of(b.sphere_half_length.begin(), b.sphere_half_length.end(),
                                   [](double half) { return half > 0.0; });
        by_rods_ = !periodic_.any && (rod_search == 1 || (rod_search < 0 && n >= 2 * b.n_bodies()));
        if (by_rods_) bin_rods(b);
        rod_near_.resize(n_threads);
        thread_found_.resize(n_threads);
        thread_offset_.assign(n_threads + 1, 0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
        {
        const int t = thread_id();
        auto& out = thread_found_[t];
        std::size_t n_out = 0;  // out[0, n_out) holds the pairs; out is only grown
        std::array<long, Dim> c{};
        int i_begin = static_cast<int>(static_cast<long>(n) * t / n_threads);
        int i_end = static_cast<int>(static_cast<long>(n) * (t + 1) / n_threads);
        if (by_rods_) {
            const int nb = b.n_bodies();
            const int a0 = static_cast<int>(static_cast<long>(nb) * t / n_threads);
            const int a1 = static_cast<int>(static_cast<long>(nb) * (t + 1) / n_threads);
            i_begin = b.first_sphere[a0], i_end = b.first_sphere[a1];
            search_rods(b, a0, a1, out, n_out, rod_near_[t]);
        } else
        for (int i = i_begin; i < i_end; ++i) {
            const int bi = b.sphere_body[i];
            const int after_i = b.first_sphere[bi + 1];
            const bool fixed_i = b.fixed[bi];
            const double sigma_i = half_skin_[bi];
            const Vec x_i = b.sphere_x[i];
            const double bound_i = b.sphere_r[i] + b.sphere_half_length[i];
            const bool capsule_i = b.sphere_half_length[i] > 0.0;
            cell_of(wrapped_[i], c);
            // The neighbouring cells are visited as runs along x (cells x-1, x, x+1 are
            // consecutive in the grid: one run, or two where a periodic x wraps) for each of
            // the 3^(Dim-1) rows around; the other axes' row coordinates are found once per
            // sphere (wrapped, or -1 off the grid). Cells hold one or two spheres: a loop per
            // cell ended in a mispredicted branch per cell, which cost more than the tests.
            std::array<std::array<long, 3>, Dim> nb{};
            std::array<bool, 3> across{};  // the row lies across the sheared faces
            for (int a = 1; a < Dim; ++a)
                for (int e = 0; e < 3; ++e) {
                    long ca = c[a] + e - 1;
                    const bool out_of_box = ca < 0 || ca >= dims[a];
                    if (ca < 0) ca = periodic_.axis[a] ? ca + dims[a] : -1;
                    else if (ca >= dims[a]) ca = periodic_.axis[a] ? ca - dims[a] : -1;
                    nb[a][e] = ca;
                    if (a == Periodic<Dim>::gradient) across[e] = periodic_.shear && out_of_box;
                }
            long x_from[2], x_to[2];  // inclusive cell ranges along x
            int n_runs = 1;
            if (!periodic_.axis[0]) {
                x_from[0] = std::max(c[0] - 1, 0L), x_to[0] = std::min(c[0] + 1, dims[0] - 1);
            } else if (c[0] == 0) {
                x_from[0] = 0, x_to[0] = 1, x_from[1] = x_to[1] = dims[0] - 1, n_runs = 2;
            } else if (c[0] == dims[0] - 1) {
                x_from[0] = x_to[0] = 0, x_from[1] = dims[0] - 2, x_to[1] = dims[0] - 1, n_runs = 2;
            } else {
                x_from[0] = c[0] - 1, x_to[0] = c[0] + 1;
            }
            const std::size_t first = n_out;
            std::array<int, Dim> o{};  // row offsets (axes 1..Dim-1), 0..2
            for (;;) {
                long row = 0;
                bool ok = true;
                for (int a = Dim - 1; a >= 1; --a) {
                    const long ca = nb[a][o[a]];
                    ok = ok && ca >= 0;
                    row = (row + ca) * dims[a - 1];
                }
                // Across the sheared faces the image row is displaced by the offset: its whole
                // length is searched. A pair whose image lies across those faces (found in such a
                // row, or in a near row when a sphere sticks out of the box) is listed with the
                // margin the offset may move before a rebuild.
                const bool row_across = across[o[Periodic<Dim>::gradient]];
                const long whole_from[1] = {0}, whole_to[1] = {dims[0] - 1};
                const long* from = row_across ? whole_from : x_from;
                const long* to = row_across ? whole_to : x_to;
                if (ok)
                    for (int r = 0; r < (row_across ? 1 : n_runs); ++r) {
                        const int m0 = cell_start_[row + from[r]], m1 = cell_start_[row + to[r] + 1];
                        if (out.size() < n_out + (m1 - m0)) out.resize(2 * (n_out + (m1 - m0)) + 64);
                        Found* dst = out.data();
                        // Branch-free: every candidate is tested and written, and kept (the count
                        // advanced) when it is near, of a later body (a rod's spheres are
                        // consecutive, so j >= after_i), and not fixed with i fixed.
                        for (int m = m0; m < m1; ++m) {
                            const Cell& cj = cells_[m];
                            const int j = cj.sphere;
                            const int image = image_of(x_i, cj.x);
                            const double cut = bound_i + cj.bound + (sigma_i + cj.sigma) + (crosses(image) ? shear_margin : 0.0);
                            const Vec xj = cj.x + shift[image];
                            bool near = (xj - x_i).squaredNorm() < cut * cut;
                            near = near && j >= after_i && !(fixed_i && b.fixed[cj.body]);
                            dst[n_out] = {i, j, image};
                            n_out += near;
                        }
                    }
                int a = 1;
                while (a < Dim && o[a] == 2) o[a++] = 0;
                if (a == Dim) break;
                ++o[a];
            }
            if (any_capsule_) capsule_filter(b, i, capsule_i, out, first, n_out);
            // Increasing j within i: memory order of the second spheres, and an order that does
            // not depend on how the cells happened to be visited (a handful per sphere: an
            // insertion sort).
            for (std::size_t e = first + 1; e < n_out; ++e) {
                const Found f = out[e];
                std::size_t k = e;
                for (; k > first && out[k - 1].j > f.j; --k) out[k] = out[k - 1];
                out[k] = f;
            }
        }
        out.resize(n_out);
#pragma omp barrier
#pragma omp single
        {
        pairs.resize(join_offsets(thread_found_, thread_offset_));
        pair_xi2.resize(any_capsule_ ? pairs.size() : 0);
        }
        // Each thread writes its part of the list in place. Springs are carried from the old
        // list, whose pairs of each i are in increasing j too: a merge.
        // And where each first sphere's pairs begin, for the next build's merge.
        long o = thread_offset_[t];
        int m = 0, m_end = 0, last_i = -1, next_first = i_begin;
        for (const Found& f : out) {
            if (f.i != last_i) {
                last_i = f.i, m = old_first_[f.i], m_end = old_first_[f.i + 1];
                while (next_first <= f.i) pair_first_[next_first++] = static_cast<int>(o);
            }
            while (m < m_end && old_pairs_[m].j < f.j) ++m;
            const bool kept = m < m_end && old_pairs_[m].j == f.j;
            pairs[o] = {f.i, f.j, kept ? old_pairs_[m].xi : Vec::Zero(), b.sphere_body[f.i], b.sphere_body[f.j], f.image, -1};
            if (any_capsule_) pair_xi2[o] = kept && !old_xi2_.empty() ? old_xi2_[m] : Vec(Vec::Zero());
            ++o;
        }
        while (next_first < i_end) pair_first_[next_first++] = static_cast<int>(o);
        if (t == n_threads - 1) pair_first_[n] = static_cast<int>(o);
        }
        pair_first_valid_ = true;
    }

    /// Capsules: their bounding spheres lie, so the core segments decide; drops the entries of
    /// out[first, n_out) (partners of sphere i) whose cores are further apart than the cut.
    void capsule_filter(const Bodies<Dim>& b, int i, bool capsule_i, std::vector<Found>& out, std::size_t first,
                        std::size_t& n_out) const {
        const int bi = b.sphere_body[i];
        bool dropped = false;
        for (std::size_t e = first; e < n_out; ++e) {
            const Found f = out[e];
            const double hj = b.sphere_half_length[f.j];
            if (!capsule_i && hj == 0.0) continue;
            const double hi_ = b.sphere_half_length[i];
            const int bj = b.sphere_body[f.j];
            const Vec xj = b.sphere_x[f.j] + shift[f.image];
            const Vec u = (2.0 * hi_) * b.a[bi], v = (2.0 * hj) * b.a[bj];
            const Vec p0 = b.sphere_x[i] - 0.5 * u, q0 = xj - 0.5 * v;
            double sa = 0.0, tb = 0.0;
            geometry::closest_parameters(p0, u, q0, v, sa, tb);
            const double reach = b.sphere_r[i] + b.sphere_r[f.j] + (half_skin_[bi] + half_skin_[bj]) +
                                 (crosses(f.image) ? shear_margin : 0.0);
            if (!((q0 + tb * v - p0 - sa * u).squaredNorm() < reach * reach)) out[e].j = -1, dropped = true;
        }
        if (dropped) {
            std::size_t kept = first;
            for (std::size_t e = first; e < n_out; ++e)
                if (out[e].j >= 0) out[kept++] = out[e];
            n_out = kept;
        }
    }

    /// The bodies binned by centre for the rod search: cells of (2 R_max + skin) / rod_cell_depth,
    /// R being a body's furthest sphere centre from its centre (E) plus its spheres' bound, so two
    /// bodies that can list a pair lie at most rod_cell_depth cells apart along each axis.
    void bin_rods(const Bodies<Dim>& b) {
        const int nb = b.n_bodies();
        rods_.resize(nb);
        double R_max = 0.0;
        Vec lo = Vec::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
        for (int k = 0; k < nb; ++k) {
            Rod& r = rods_[k];
            r.x = b.x[k], r.a = b.a[k];
            r.E = 0.0, r.bound = 0.0;
            for (int s = b.first_sphere[k]; s < b.first_sphere[k + 1]; ++s) {
                r.E = std::max(r.E, std::abs(b.sphere_offset[s]));
                r.bound = std::max(r.bound, b.sphere_r[s] + b.sphere_half_length[s]);
            }
            r.first = b.first_sphere[k], r.N = b.first_sphere[k + 1] - r.first;
            r.inv_s = r.N > 1 ? 1.0 / b.shape[k].s : 0.0;  // (the scene checks s > 0)
            r.fixed = b.fixed[k];
            r.sigma = half_skin_[k];
            r.scale = r.x.cwiseAbs().maxCoeff() + r.E;
            R_max = std::max(R_max, r.E + r.bound);
            lo = lo.cwiseMin(r.x), hi = hi.cwiseMax(r.x);
        }
        // Cells of a half of that, searched two deep: the 5^Dim cells around hold fewer
        // bodies than 3^Dim cells of the full size.
        double h = (2.0 * R_max + 2.0 * half_skin_max_) * (1.0 + 1e-6) / rod_cell_depth;
        for (;;) {
            double total = 1.0;
            for (int a = 0; a < Dim; ++a) {
                rod_dims_[a] = detail::cells_along(hi[a] - lo[a], h);
                total *= static_cast<double>(rod_dims_[a]);
            }
            if (total <= 4.0 * nb + 64) break;
            h *= 1.5;
        }
        rod_lo_ = lo, rod_h_ = h;
        long n_cells = 1;
        for (int a = 0; a < Dim; ++a) n_cells *= rod_dims_[a];
        rod_cell_start_.assign(n_cells + 1, 0);
        rod_cell_.resize(nb);
        for (int k = 0; k < nb; ++k) {
            std::array<long, Dim> c{};
            rod_cell_[k] = static_cast<int>(rod_cell_of(rods_[k].x, c));
            ++rod_cell_start_[rod_cell_[k] + 1];
        }
        for (long k = 0; k < n_cells; ++k) rod_cell_start_[k + 1] += rod_cell_start_[k];
        rod_keys_.resize(nb);
        fill_.assign(rod_cell_start_.begin(), rod_cell_start_.end() - 1);
        for (int k = 0; k < nb; ++k)
            rod_keys_[fill_[rod_cell_[k]]++] = {rods_[k].x, rods_[k].E + rods_[k].bound, rods_[k].sigma, k, rods_[k].fixed};
    }
    long rod_cell_of(const Vec& x, std::array<long, Dim>& c) const {
        long idx = 0;
        for (int a = Dim - 1; a >= 0; --a) {
            c[a] = std::clamp(static_cast<long>((x[a] - rod_lo_[a]) / rod_h_), 0L, rod_dims_[a] - 1);
            idx = idx * rod_dims_[a] + c[a];
        }
        return idx;
    }

    /// The pairs of the spheres of bodies [a0, a1) with later bodies, by whole rods, in three
    /// stages: the later bodies whose centres are near enough (branch-free over the runs of
    /// neighbouring cells); for each, the range of this rod's spheres that come within the cut
    /// of the other rod's axis line (a quadratic in the position along this rod); and for each
    /// sphere in range, only the window of the other rod's spheres around its projection on
    /// that axis (the spheres are equally spaced on it), each tested exactly as the sphere
    /// search tests it. So the same pairs as the sphere grid lists, in the same order (i, then
    /// j), with far fewer tests: a rod of 11 spheres meets a handful of rods, not the hundred-odd
    /// spheres of the 27 cells around each of its spheres. Every stage is conservative by a
    /// relative 1e-7 of the cut (1e-6 of the spacing for the index windows), far above the
    /// rounding of the sphere positions off the ideal axis.
    void search_rods(const Bodies<Dim>& b, int a0, int a1, std::vector<Found>& out, std::size_t& n_out,
                     std::vector<Near>& near) const {
        const double grow = 1.0 + 1e-7;
        auto seg_dist2 = [](const Vec& p, const Rod& r) {
            const Vec d = p - r.x;
            const double t = std::clamp(d.dot(r.a), -r.E, r.E);
            return (d - t * r.a).squaredNorm();
        };
        for (int ka = a0; ka < a1; ++ka) {
            const Rod& A = rods_[ka];
            const double R_A = A.E + A.bound;
            std::array<long, Dim> c{}, c0{}, c1{};
            rod_cell_of(A.x, c);
            for (int a = 0; a < Dim; ++a)
                c0[a] = std::max(c[a] - rod_cell_depth, 0L), c1[a] = std::min(c[a] + rod_cell_depth, rod_dims_[a] - 1);
            // 1. Later bodies with centres within R_A + R_B + their half skins, the cells visited as runs
            //    along x (consecutive in the grid).
            std::size_t n_near = 0;
            std::array<long, Dim> q = c0;
            for (;;) {
                long row = 0;
                for (int a = Dim - 1; a >= 1; --a) row = (row + q[a]) * rod_dims_[a - 1];
                const int m0 = rod_cell_start_[row + c0[0]], m1 = rod_cell_start_[row + c1[0] + 1];
                if (near.size() < n_near + (m1 - m0)) near.resize(2 * (n_near + (m1 - m0)) + 16);
                Near* dst = near.data();
                for (int m = m0; m < m1; ++m) {
                    const RodKey& key = rod_keys_[m];
                    const double reach = (R_A + key.R + (A.sigma + key.sigma)) * grow;
                    const bool pass = key.body > ka && !(A.fixed && key.fixed) && (key.x - A.x).squaredNorm() < reach * reach;
                    dst[n_near].body = key.body;
                    n_near += pass;
                }
                int a = 1;
                while (a < Dim && q[a] == c1[a]) q[a] = c0[a], ++a;
                if (a == Dim) break;
                ++q[a];
            }
            // 2. The range of A's spheres near each one's axis line (a point for a single
            //    sphere or capsule: its centre), in increasing body.
            std::size_t kept = 0;
            for (std::size_t e = 0; e < n_near; ++e) {
                const Rod& B = rods_[near[e].body];
                const double cut = (A.bound + B.bound + (A.sigma + B.sigma)) * grow;
                // Each centre against the other's segment of sphere centres first (cheap, and
                // robust: point-segment distances do not cancel).
                const double ra = B.E + cut, rb = A.E + cut;
                if (seg_dist2(B.x, A) >= ra * ra || seg_dist2(A.x, B) >= rb * rb) continue;
                int k0 = 0, k1 = A.N - 1;
                if (A.N > 1) {
                    const Vec d0 = A.x - B.x;
                    Vec p = d0, u = A.a;
                    if (B.N > 1) p -= d0.dot(B.a) * B.a, u -= A.a.dot(B.a) * B.a;
                    const double u2 = u.squaredNorm();
                    if (u2 > 1e-6) {  // (else nearly parallel: every sphere of A is in range)
                        const double o = -p.dot(u) / u2;
                        const double f_min = (p + o * u).squaredNorm();
                        if (f_min >= cut * cut) continue;
                        const double hw = std::sqrt((cut * cut - f_min) / u2) + 1e-6 * (cut + A.E + std::abs(o));
                        const double lo = (o - hw + A.E) * A.inv_s, hi = (o + hw + A.E) * A.inv_s;
                        if (hi < -1e-6 || lo > A.N - 1 + 1e-6) continue;
                        k0 = static_cast<int>(std::ceil(std::max(lo - 1e-6, 0.0)));
                        k1 = static_cast<int>(std::floor(std::min(hi + 1e-6, A.N - 1.0)));
                        if (k0 > k1) continue;
                    }
                }
                near[kept++] = {near[e].body, A.first + k0, A.first + k1};
            }
            for (std::size_t e = 1; e < kept; ++e) {  // by body: the partners come in increasing j
                const Near r = near[e];
                std::size_t k = e;
                for (; k > 0 && near[k - 1].body > r.body; --k) near[k] = near[k - 1];
                near[k] = r;
            }
            // 3. Per sphere, the window of each rod in range.
            for (int i = A.first; i < A.first + A.N; ++i) {
                const Vec x_i = b.sphere_x[i];
                const double bound_i = b.sphere_r[i] + b.sphere_half_length[i];
                const double scale_i = x_i.cwiseAbs().maxCoeff();
                const std::size_t first = n_out;
                for (std::size_t e = 0; e < kept; ++e) {
                    if (i < near[e].i0 || i > near[e].i1) continue;
                    const Rod& B = rods_[near[e].body];
                    int k0 = 0, k1 = B.N - 1;
                    if (B.N > 1) {
                        const double cut =
                            (bound_i + B.bound + (A.sigma + B.sigma)) * grow + 1e-14 * (scale_i + B.scale);
                        const Vec d = x_i - B.x;
                        const double t = d.dot(B.a);
                        const double perp2 = (d - t * B.a).squaredNorm();
                        if (perp2 >= cut * cut) continue;
                        const double w = std::sqrt(cut * cut - perp2);
                        const double u0 = (t - w + B.E) * B.inv_s, u1 = (t + w + B.E) * B.inv_s;
                        if (u1 < -1e-6 || u0 > B.N - 1 + 1e-6) continue;
                        k0 = static_cast<int>(std::ceil(std::max(u0 - 1e-6, 0.0)));
                        k1 = static_cast<int>(std::floor(std::min(u1 + 1e-6, B.N - 1.0)));
                    }
                    if (out.size() < n_out + (k1 - k0 + 1)) out.resize(2 * (n_out + (k1 - k0 + 1)) + 64);
                    Found* dst = out.data();
                    for (int k = k0; k <= k1; ++k) {  // the sphere search's test, branch-free
                        const int j = B.first + k;
                        const double cut = bound_i + (b.sphere_r[j] + b.sphere_half_length[j]) + (A.sigma + B.sigma);
                        const Vec xj = b.sphere_x[j] + shift[0];
                        dst[n_out] = {i, j, 0};
                        n_out += (xj - x_i).squaredNorm() < cut * cut;
                    }
                }
                if (any_capsule_) capsule_filter(b, i, b.sphere_half_length[i] > 0.0, out, first, n_out);
            }
        }
    }

    void build_walls(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t) {
        old_walls_.swap(wall_contacts);
        wall_contacts.clear();
        const long nm = static_cast<long>(b.mobile.size());
        if (walls.empty() || nm == 0) return;
        const int n_threads = team_size(b.n_spheres());
        thread_walls_.resize(n_threads);
        thread_near_.resize(n_threads);
        thread_wall_offset_.assign(n_threads + 1, 0);
#pragma omp parallel num_threads(n_threads) if (n_threads > 1)
        {
        const int th = thread_id();
        // Each thread lists the spheres of a contiguous run of mobile bodies (increasing sphere
        // index), so joining the runs in order gives the list of one thread.
        auto& out = thread_walls_[th];
        out.clear();
        const long m0 = nm * th / n_threads, m1 = nm * (th + 1) / n_threads;
        auto& near = thread_near_[th];  // the walls a body's bounding sphere comes within its skin of
        // Old entries are ordered by (sphere, wall): merge, from the run's first sphere.
        std::size_t o = 0;
        if (m0 < m1) {
            const int first = b.first_sphere[b.mobile[m0]];
            o = std::lower_bound(old_walls_.begin(), old_walls_.end(), first,
                                 [](const auto& e, int k) { return e.sphere < k; }) - old_walls_.begin();
        }
        for (long m = m0; m < m1; ++m) {
            const int body = b.mobile[m];
            // Whole body first: the distance to a convex wall (or the side of a plane) changes
            // by at most |offset| from the body's centre to a sphere's, so a wall that the bound
            // R = max(|offset| + r + half length) keeps beyond its skin lists none of its spheres.
            // A hair of slack keeps the test from deciding on rounding.
            double R = 0.0;
            for (int k = b.first_sphere[body]; k < b.first_sphere[body + 1]; ++k)
                R = std::max(R, std::abs(b.sphere_offset[k]) + b.sphere_r[k] + b.sphere_half_length[k]);
            near.clear();
            for (std::size_t q = 0; q < walls.size(); ++q) {
                if (!walls[q].active(t)) continue;
                Vec nrm;
                if (walls[q].overlap(b.x[body], R, nrm) > -(2.0 * half_skin_[body]) * (1.0 + 1e-9) - 1e-12 * R)
                    near.push_back(static_cast<int>(q));
            }
            if (near.empty()) continue;
            for (int k = b.first_sphere[body]; k < b.first_sphere[body + 1]; ++k)
                for (int q : near) {
                    const auto& w = walls[q];
                    if (!wall_listed(b, k, w, t)) continue;
                    while (o < old_walls_.size() &&
                           (old_walls_[o].sphere < k || (old_walls_[o].sphere == k && old_walls_[o].wall < w.id)))
                        ++o;
                    Vec xi = Vec::Zero(), xi2 = Vec::Zero();
                    if (o < old_walls_.size() && old_walls_[o].wall == w.id && old_walls_[o].sphere == k)
                        xi = old_walls_[o].xi, xi2 = old_walls_[o].xi2;
                    out.push_back({k, w.id, xi, xi2});
                }
        }
#pragma omp barrier
#pragma omp single
        wall_contacts.resize(join_offsets(thread_walls_, thread_wall_offset_));
        std::copy(out.begin(), out.end(), wall_contacts.begin() + thread_wall_offset_[th]);
        }
    }
};

}  // namespace rodem
