// SPDX-License-Identifier: MIT
// NeighborList<Dim>: Verlet lists of sphere pairs and sphere-wall pairs within a skin, built with a
// cell grid (cost linear in the number of spheres) and rebuilt when a sphere has moved more than
// half the skin (its body's own half skin: fast bodies in free flight get larger ones, see
// set_half_skins). Each entry carries its contact's tangential spring, carried over on rebuild, so
// history lookup is O(1) in the force pass. Spheres of one body never pair; nor do two fixed ones.
// A pair's first sphere is of the body with the lower id, so that its contact is computed the same
// way (the same bits) however the bodies are numbered: renumbered in cell order, or a share.
//
// Periodic axes: each pair stores the image shift of its second sphere found at the build, and
// bodies are wrapped into the box only at builds (as LAMMPS remaps atoms at reneighbouring), so
// the force pass needs no minimum-image search; between builds a body is at most its half skin
// outside the box.
//
// Blocks: the bodies are cut into contiguous ranges holding about equal numbers of contacts. The
// force pass runs block by block (in parallel); a block adds its contacts' forces straight into
// its own bodies, and a pair whose second body lies in another block leaves that body's share in
// a slot that the other block adds after its own contacts. The sums are exact (exact_sum.hpp),
// so a body's force is the same whatever the order of its contacts: bit-identical results on any
// number of threads or processes.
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
#include "rodem/neighbor/wall_grid.hpp"
#include "rodem/walls.hpp"

namespace rodem {

struct ByteWriter;
struct ByteReader;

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
    int slot = -1;                  ///< boundary slot of j's share (j in another block), else -1
};

template <int Dim>
struct WallContact {
    int sphere, wall;
    typename Space<Dim>::Vec xi, xi2;
};

/// What the rule of the grown skins (NeighborList::set_half_skins) needs from the processes of
/// a distributed run, so that each body's skin is the one a single process holding every body
/// gives it: its close partners counted wherever its pairs are listed, and the reference speed
/// taken over every process's mobile bodies. Collective: every process calls each in the same
/// order. Null where one process holds every body.
struct SkinCensus {
    virtual ~SkinCensus() = default;
    /// Adds to each body this process owns what other processes counted for it (their ghosts of
    /// it); a ghost's own count here goes to its owner.
    virtual void add_counts(std::vector<int>& per_body) = 0;
    virtual double max(double value) = 0;
    virtual long sum(long value) = 0;
    /// The k-th smallest (from 0) of every process's values together (finite, non-negative).
    virtual double select(const std::vector<double>& values, long k) = 0;
};

template <int Dim>
class NeighborList {
  public:
    using Vec = typename Space<Dim>::Vec;
    static constexpr int n_images = Space<Dim>::n_images;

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
    /// The box's upper corner [m] and the time [s] at the last build: with built_offset, the box
    /// and the walls the lists were built in.
    Vec built_hi = Vec::Zero();
    double built_t = 0.0;
    /// 1: the lists hold the springs alone, and the last build's reference (each body's pose
    /// and half skin, the box and the time) is kept, so that a build there (Solver's
    /// build_at_reference) gives that build's lists: a distributed run's gathered state.
    char springs_only = 0;
    /// Per body at the last build: centre [m], axis, half skin [m].
    const std::vector<Vec>& built_positions() const { return built_x_; }
    const std::vector<Vec>& built_axes() const { return built_a_; }
    const std::vector<double>& half_skins() const { return half_skin_; }
    /// After install_springs: the reference of the build those springs come from, per body of b
    /// (springs_only becomes 1).
    void set_reference(const Bodies<Dim>& b, std::vector<Vec> x, std::vector<Vec> a, std::vector<double> h);
    /// Whether the lists hold springs alone (installed or restored, not built): the next build's
    /// skins cannot grow (no crowding counts), and the one after can.
    bool springs_alone() const { return springs_alone_; }
    /// After install_springs, without a reference: the per-body records sized to the bodies of
    /// b (the reaches, the ungrown half skins), the positions of no build (stale).
    void drop_reference(const Bodies<Dim>& b);
    /// Whether image `image` lies across the sheared (gradient) faces.
    bool crosses(int image) const {
        constexpr int place = n_images / 3;  // 3^gradient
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
    /// Per block, 1 when its bodies and every second body of its pairs are single spheres: the
    /// force pass takes its compiled path for spheres there (no cores, no compound contacts).
    std::vector<std::uint8_t> block_spheres;
    int n_sphere_blocks() const { return n_sphere_blocks_; }
    /// Sets block_spheres from the blocks and the bodies' shapes (each build; a loaded state).
    void mark_sphere_blocks(const Bodies<Dim>& b);

    /// The contact pass's work on each body (the first body of its pairs), as add(body, work):
    /// a listed pair costs its distance test every step, one that touches now the whole contact
    /// too, about ten times more (silo profile); wall contacts likewise. Positions only.
    template <class Add>
    void each_load(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, Add&& add) const {
        constexpr long touch_weight = 8;
        for (const auto& p : pairs) add(b.sphere_body[p.i], 1 + touch_weight * within(b, p, 0.0));
        for (const auto& w : wall_contacts) {
            Vec n;
            const double r = b.sphere_r[w.sphere] + b.sphere_half_length[w.sphere];
            add(b.sphere_body[w.sphere], 1 + touch_weight * (walls[w.wall].overlap(b.sphere_x[w.sphere], r, n) > 0.0));
        }
    }

    /// The half skins [m] a build now would give the bodies (set_half_skins). A distributed
    /// run's owners send them with their bodies, so that every process lists a body's pairs
    /// within the same skin (its own count of neighbours would differ).
    /// With a census, of the bodies this process owns (the others' are not meaningful).
    std::vector<double> next_half_skins(const Bodies<Dim>& b, SkinCensus* census = nullptr) {
        given_half_skins_.clear();  // (by the rule, from the bodies now)
        set_reaches(b);
        census_ = census;
        grow_half_skins(b);  // (on every process, with no bodies too: the census is collective)
        census_ = nullptr;
        return half_skin_;
    }
    /// The half skins of the next build, per body (each given by the body's owner).
    void give_half_skins(std::vector<double> h) { given_half_skins_ = std::move(h); }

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
    void remap(const std::vector<int>& new_index);

    /// The bodies were replaced (a process's share of a distributed run, parallel/domain.hpp):
    /// the lists become the given springs alone (pairs by (i, j) with i < j, their second
    /// springs alongside or none; wall contacts by (sphere, wall)), for the rebuild that must
    /// follow to carry over.
    void install_springs(std::vector<PairContact<Dim>> springs, std::vector<Vec> springs2,
                         std::vector<WallContact<Dim>> walls);

    /// The lists and their reference positions, for checkpoints (neighbor/detail/neighbor_state.hpp);
    /// without bodies: empty lists, to be built (Solver::save_state).
    void save(ByteWriter& out, bool with_bodies = true) const;
    /// Restores what save wrote, checking what the force pass and the next build index by.
    void load(ByteReader& in);

    /// Whether some sphere or capsule comes closer to the core x +- h a (h = 0: the point x)
    /// than reach + its radius: the insertion test, with each body's core (a sphere's centre, a
    /// capsule's axis segment). Valid while the lists are current (every sphere within skin/2 of
    /// where the last build binned it): the last build's grid then finds exactly the spheres a
    /// full scan would; else every sphere is tested.
    bool any_within(const Bodies<Dim>& b, const Vec& x, const Vec& a, double h, double reach);

    /// Body k was just added (the last body). Without periodic axes, and when the lists are
    /// otherwise current, its contacts are found now and kept with the extras (the lists stay
    /// valid: no rebuild for each poured rod); else the next force pass rebuilds.
    /// A sphere that was in the last build may have moved skin/2 since, and may move skin/2
    /// back before the next, while the new one moves skin/2: so a new pair is listed within
    /// 1.5 skin, not one. The pairs found are the same whether the cell grid of the last build
    /// is at hand or not (after a restart every sphere is tested), so a restarted run lists what
    /// the uninterrupted one did.
    void add_body(const Bodies<Dim>& b, int k, const std::vector<Wall<Dim>>& walls, double t);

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
    int team_size(int n) const;
    /// Where each thread's run starts in the joined list (offset[0] = 0), and its length.
    template <class T>
    static long join_offsets(const std::vector<std::vector<T>>& runs, std::vector<long>& offset);
    static int thread_id() {
#ifdef _OPENMP
        return omp_get_thread_num();
#else
        return 0;
#endif
    }

  public:

    /// Builds the lists from the bodies as they are (wrapped into the periodic box).
    void build(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t);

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
    void sort_with_xi2(Less less);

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
    /// (A distributed run: the half skins its owners gave, given_half_skins_, when there are.)
    void set_half_skins(const Bodies<Dim>& b);
    /// The rule above, into half_skin_ (and half_skin_max_), over every process's bodies
    /// through census_ when there is one.
    void grow_half_skins(const Bodies<Dim>& b);
    /// u_ref of the rule for the speeds u of the mobile bodies here, of n_mobile in all
    /// (collective with census_); 0 when some speed is not finite.
    double reference_speed(std::vector<double>& u, long n_mobile, double growth) const;
    /// half_skin2_ and half_skin_max_ from half_skin_.
    void derive_half_skins();
    /// Per body, its furthest sphere point from the axis centre (reach_).
    void set_reaches(const Bodies<Dim>& b);

    /// Whether sphere k and wall w make a listed contact: the wall is in place and the sphere
    /// (its bounding sphere, for a capsule) within twice its body's half skin of it (walls
    /// stand still, so once would do; twice keeps the lists of a uniform skin).
    bool wall_listed(const Bodies<Dim>& b, int k, const Wall<Dim>& w, double t) const;

    /// The spheres of the last build that may now lie within `reach` + their own bound of x,
    /// into found_ (binned where they were at the build, at most a half skin from where they are).
    void gather_near(const Vec& x, double reach);

    /// Moves the extras into the main lists, in their orders (pairs by (i, j), wall contacts by
    /// (sphere, wall): the added spheres come last), so that a build carries their springs.
    void fold_extras();

    static void save_lists(ByteWriter& out, const std::vector<PairContact<Dim>>& ps, const std::vector<Vec>& xi2,
                           const std::vector<WallContact<Dim>>& ws);
    static void load_lists(ByteReader& in, std::vector<PairContact<Dim>>& ps, std::vector<Vec>& xi2,
                           std::vector<WallContact<Dim>>& ws);
    char stale_ = 1;
    std::vector<Vec> built_x_, built_a_;  ///< per body at the last build
    std::vector<double> reach_;          ///< per body: furthest sphere point from the axis centre [m]
    std::vector<double> half_skin_;      ///< per body: how far it may move before a rebuild [m]
    std::vector<double> half_skin2_;     ///< their squares [m^2]
    double half_skin_max_ = 0.0;         ///< the largest (at least skin / 2) [m]
    std::vector<double> speed_scratch_;
    int n_sphere_blocks_ = 0;  ///< the 1s of block_spheres (mark_sphere_blocks)
    std::vector<double> given_half_skins_;  ///< for the next build (give_half_skins), or empty
    std::vector<int> n_close_;
    SkinCensus* census_ = nullptr;  ///< during next_half_skins only
    /// The lists hold springs alone (installed or restored, not built): they cannot count a
    /// body's crowding partners, so the next build's skins do not grow.
    bool springs_alone_ = false;
    static constexpr int crowd_limit = 4;
    std::vector<int> cell_start_, cell_items_, sphere_cell_, body_block_, fill_;
    std::vector<long> load_;
    std::vector<Vec> wrapped_;
    struct Cell {
        Vec x;         ///< sphere centre (not wrapped: images are found from it) [m]
        double bound;  ///< radius plus capsule half length [m]
        double sigma;  ///< its body's half skin [m]
        int sphere, id;  ///< (its body's id: a pair is listed under the body of the lower id)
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
    WallGrid<Dim> wall_grid_;  ///< the walls' boxes, when there are many (rebuilt with the lists)
    std::vector<std::vector<char>> thread_seen_;  ///< per thread, the grid search's flags
    std::vector<std::vector<int>> thread_cand_;   ///< per thread, its candidates
    std::vector<int> grid_found_;  ///< scratch of add_body's grid search
    std::vector<char> grid_seen_;
    /// The rod search (search_rods): a body's centre, unit axis, furthest sphere centre from
    /// it along the axis E [m], sphere bound (radius plus capsule half length) [m], spheres
    /// [first, first + N) spaced 1 / inv_s [m] apart.
    struct Rod {
        Vec x, a;
        double E, bound, inv_s;
        double sigma;  ///< half skin [m]
        double scale;  ///< largest |coordinate| of the centre plus E [m]: the rounding slack's scale
        int first, N, id;
        char fixed;
    };
    /// What the centre test reads, in cell order: R = E + bound [m].
    struct RodKey {
        Vec x;
        double R, sigma;
        int body, id;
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

    void set_shifts();
    /// Whether listed pair p's spheres (their bounding spheres, for capsules) are now closer than
    /// their bounds plus `extra` [m] (0: touching), in the image of the build.
    bool within(const Bodies<Dim>& b, const PairContact<Dim>& p, double extra) const {
        const double cut = b.sphere_r[p.i] + b.sphere_half_length[p.i] + b.sphere_r[p.j] + b.sphere_half_length[p.j] + extra;
        return (b.sphere_x[p.j] + shift[p.image] - b.sphere_x[p.i]).squaredNorm() < cut * cut;
    }
    /// The image of x_j nearest x_i: its code in shift[].
    int image_of(const Vec& xi, const Vec& xj) const;
    /// Lees-Edwards: the gradient axis first, whose image shifts x by the offset.
    int sheared_image_of(const Vec& xi, const Vec& xj) const;

    void build_blocks(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls);

    /// The pair search's phases: the last lists kept for their springs, the spheres' extent
    /// (wrapped into a periodic box), the cell size, the spheres binned, one sphere's pairs
    /// searched in the cells around it, and a thread's pairs written with their springs.
    void build_pairs(const Bodies<Dim>& b);
    void keep_old_pairs(int n);
    void sphere_extent(const Bodies<Dim>& b, int n_threads, Vec& lo, Vec& hi, double& r_max);
    void choose_cells(const Vec& lo, const Vec& hi, double r_max, int n);
    void fill_cells(const Bodies<Dim>& b, int n_threads);
    long grid_cell(const Vec& x, std::array<long, Dim>& c) const;
    /// The cells around cell c: per axis 1..Dim-1 the three row coordinates (-1: off the
    /// grid), whether each row lies across the sheared faces, and one or two runs along x.
    struct Around {
        std::array<std::array<long, 3>, Dim> nb;
        std::array<bool, 3> across;
        long x_from[2], x_to[2];  ///< inclusive cell ranges along x
        int n_runs;
    };
    Around cells_around(const std::array<long, Dim>& c) const;
    void search_sphere(const Bodies<Dim>& b, int i, std::vector<Found>& out, std::size_t& n_out) const;
    void write_pairs(const Bodies<Dim>& b, const std::vector<Found>& out, long o, int i_begin, int i_end, bool last);

    /// Capsules: their bounding spheres lie, so the core segments decide; drops the entries of
    /// out[first, n_out) (partners of sphere i) whose cores are further apart than the cut.
    void capsule_filter(const Bodies<Dim>& b, int i, bool capsule_i, std::vector<Found>& out, std::size_t first,
                        std::size_t& n_out) const;

    /// The bodies binned by centre for the rod search: cells of (2 R_max + skin) / rod_cell_depth,
    /// R being a body's furthest sphere centre from its centre (E) plus its spheres' bound, so two
    /// bodies that can list a pair lie at most rod_cell_depth cells apart along each axis.
    void bin_rods(const Bodies<Dim>& b);
    long rod_cell_of(const Vec& x, std::array<long, Dim>& c) const;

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
                     std::vector<Near>& near) const;
    /// Its phases for rod ka: the later bodies near enough (returns how many, in near), the
    /// window of A's spheres each can reach (returns how many are kept, sorted by body), and
    /// the pairs of A's spheres with the spheres of each kept rod.
    static constexpr double rod_slack = 1.0 + 1e-7;  ///< the rod search's cuts grown for rounding
    std::size_t rods_near(int ka, std::vector<Near>& near) const;
    std::size_t rod_windows(int ka, std::vector<Near>& near, std::size_t n_near) const;
    void rod_pairs(const Bodies<Dim>& b, const Rod& A, const std::vector<Near>& near, std::size_t kept,
                   std::vector<Found>& out, std::size_t& n_out) const;

    void build_walls(const Bodies<Dim>& b, const std::vector<Wall<Dim>>& walls, double t);
};

// The build's phases are compiled once per dimension (neighbor/neighbor_list.cpp).
extern template class NeighborList<2>;
extern template class NeighborList<3>;
}  // namespace rodem
