// SPDX-License-Identifier: MIT
// Solver<Dim>: owns the state of a scene and advances it (docs/model.md). The one engine used by the
// command line, the verification harness and the benchmarks.
#pragma once
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "rodem/bodies.hpp"
#include "rodem/contact/compound.hpp"
#include "rodem/contact/hertz.hpp"
#include "rodem/contact/kernel.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/contact/normal_laws.hpp"
#include "rodem/contact/tangential.hpp"
#include "rodem/force_pass.hpp"
#include "rodem/mass_properties.hpp"
#include "rodem/neighbor/neighbor_list.hpp"
#include "rodem/periodic.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/team.hpp"
#include "rodem/walls.hpp"

namespace rodem {

/// A run that went wrong physically (non-finite state, excessive overlap, runaway speed): says
/// which body, when, and why.
struct SimulationError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

template <int Dim>
class Domain;

/// The phases of a distributed run's step, each timed (Domain::timed, summary.json's
/// "processes"): the kick-drift sweep, the step's reductions and guard, the ghosts' refresh, the
/// rebuilds (with their shares), the force pass, and the forces sent back (with the wait for the
/// slowest process).
namespace phase {
enum Phase : int { sweep, reduce, refresh, rebuild, pass, forces_back, count };
inline constexpr std::array<const char*, count> names = {"sweep", "reduce", "refresh", "rebuild", "pass", "return"};
}  // namespace phase
template <int Dim>
struct PassInputs;

template <int Dim>
class Solver {
  public:
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using AngVel = typename S::AngVel;
    using VirialMat = Eigen::Matrix<double, Dim, Dim>;

    /// Builds the state from a validated scene; throws SceneError for what only the physics can
    /// check (a time step above the stability limit).
    explicit Solver(const Scene& scene);
    /// The same scene without its bodies, taking what a solver derives from them (skin, time
    /// step and contact times, the exact sums' grids, the pressure control's limits: the bytes
    /// of another's built_constants()): a distributed run's other processes, to which process 0
    /// sends the bodies (Domain::distribute).
    Solver(const Scene& scene, std::string_view constants);
    std::string built_constants() const;

    /// One velocity-Verlet step: kick + drift, force pass, kick.
    void step();

    double time() const { return t_; }
    double dt() const { return dt_; }
    long steps() const { return steps_; }
    /// Shortest contact time in the scene [s] (what the automatic time step divides): the
    /// shorter of contact_time_single() and contact_time_compound().
    double contact_time_min() const { return t_c_min_; }
    /// Duration of the lightest single sphere contact (a rod's end hit sideways) [s].
    double contact_time_single() const { return t_c_single_; }
    /// Duration of the stiffest compound contact the bodies can form (a rod lying flat on a
    /// wall, rods side by side; contact/compound.hpp) [s]; 1e300 when none.
    double contact_time_compound() const { return t_c_compound_; }
    /// Largest stable time step [s]: user steps above it are refused.
    double stability_limit() const { return dt_limit_; }

    Bodies<Dim>& bodies() { return bodies_; }
    const Bodies<Dim>& bodies() const { return bodies_; }
    const std::vector<Wall<Dim>>& walls() const { return walls_; }
    const NeighborList<Dim>& neighbors() const { return neighbors_; }
    /// Contacts that pushed during the last force pass (sphere pairs and sphere-wall).
    int n_active_contacts() const { return pass_.n_active(); }
    /// Whether the force passes list their contacts (off: the pass writes none, at no cost).
    bool record_contacts = false;
    /// The contacts that pushed in the last recorded force pass, in the order of the lists.
    const std::vector<ContactRecord<Dim>>& recorded_contacts() const { return pass_.contacts(); }
    double kinetic_energy() const;
    /// Total linear and angular momentum (about the origin).
    Vec linear_momentum() const;
    AngVel angular_momentum() const;
    /// Sets the principal moments of body b directly (e.g. a triaxial test body).
    void set_inertia(int b, const typename S::Inertia& inertia);

    /// Adds a body during the run (a source pouring rods); returns its index. Its id is the next
    /// unused one.
    int add_body(const RodSpec& rod);
    /// Removes the bodies whose indices are listed (a sink); the others keep their ids and
    /// their contact histories.
    void remove_bodies(const std::vector<int>& indices);
    /// Whether a sphere of radius r [m] at x would overlap anything (bodies or active walls) by
    /// more than -gap [m].
    bool overlaps_anything(const Vec& x, double r, double gap) { return overlaps_anything(x, Vec::Zero(), 0.0, r, gap); }
    /// The same for a capsule of radius r whose core runs from x - h a to x + h a (a unit).
    bool overlaps_anything(const Vec& x, const Vec& a, double h, double r, double gap);

    /// Makes the axes with periodic[a] = true periodic with the box [lo, hi]; bodies are wrapped
    /// into it and contacts use the minimum image. Bodies are wrapped again at each neighbour
    /// rebuild, so between rebuilds one may be up to its half skin outside the box.
    void set_periodic(const std::array<bool, Dim>& periodic, const Vec& lo, const Vec& hi);
    const Periodic<Dim>& periodic() const { return periodic_; }
    /// Lees-Edwards shear at gamma_dot [1/s] (flow x, gradient along the vertical axis, both
    /// periodic); offset: the x displacement of the image one box up [m] (a continued state's).
    /// Velocities are lab-frame and stay as they are: a scene's bodies given no velocity start on
    /// the shear profile (the constructor), as do bodies added later without one.
    void set_shear(double shear_rate, double offset = 0.0);
    /// Constant pressure: the box height follows (p - target) / (target time) as a strain rate
    /// [1/s] (a Berendsen control), the bodies' heights scaled with it; target 0 = constant volume.
    /// Without shear (a box periodic on every axis) every length follows that strain rate
    /// (isotropic), or with each_axis its own normal stress's, the centres scaled affinely.
    void set_pressure_control(double target, double time, bool each_axis = false);
    /// The pressure control's target [Pa]; 0 without one.
    double target_pressure() const { return target_pressure_; }
    /// Per body, its periodic wraps counted per axis (Periodic::unwrapped gives the unwrapped centre).
    const std::vector<Vec>& unwrap_shift() const { return unwrap_; }
    /// Sum over the pair contacts of f (x_j - x_i)^T at the last force pass that summed it [N m]
    /// (stress.hpp): every virial_every steps (and every pressure_every under a pressure control).
    const VirialMat& pair_virial() const { return pass_.pair_virial(); }
    long virial_every = 0;
    /// Steps between the pressure control's corrections (each sums the contact stress, a
    /// serial sweep of the bodies: every step would cost a tenth more per step at 1e4 spheres).
    long pressure_every = 10;
    /// Body b's solid volume [m^3] (2D: area times the thickness its mass was taken with).
    double body_volume(int b) const { return bodies_.mass[b] / materials_[bodies_.material[b]].density; }
    /// The scene's 2D thickness [m] (0: each rod its own diameter).
    double thickness() const { return thickness_; }

    /// Changes dt [s] from now on (stability studies); no limit is checked here.
    void set_time_step(double dt) { dt_ = dt; }

    void set_gravity(const Vec& g) { gravity_ = g; }
    const Vec& gravity() const { return gravity_; }
    /// A constant extra force [N] and torque on body b, added in every force pass until changed.
    void set_external_load(int b, const Vec& f, const AngVel& torque);

    /// Guards: abort with SimulationError when an overlap exceeds this fraction of the smaller
    /// diameter, or a speed exceeds speed_limit [m/s].
    double overlap_limit = 0.1;
    /// Body loops with fewer mobile bodies and spheres than this run on one thread (thread
    /// start-up costs more than they save; a rod's update is a sphere's per sphere).
    long parallel_threshold = 2000;
    /// A body added while the neighbour lists are current gets its contacts listed on its own
    /// (false: the lists are rebuilt, as for a removal).
    bool incremental_insertion = true;
    /// Whether the body sweeps run on the thread team (see parallel_threshold).
    bool parallel_sweeps() const;
    /// The size of the thread team, step by step: at most the caller's thread count, fewer while
    /// fewer run faster (a shared machine; rodem/team.hpp). adaptive = false keeps the count.
    TeamGovernor team;
    double speed_limit = 1e300;
    /// Scenes of at least sort_threshold spheres renumber their bodies in cell order at every
    /// sort_every-th neighbour rebuild, so that spheres close in space are close in memory (a
    /// distributed run's processes, theirs at every share).
    /// Body ids stay; body indices change then (outputs are written in id order).
    long sort_threshold = 4096;
    long sort_every = 10;
    /// Contacts per block of the parallel force pass; the blocks, not the threads, fix the
    /// order of the force sums (see neighbor_list.hpp).
    long block_contacts = 4096;
    /// Pair search by whole rods or by spheres (NeighborList::rod_search; -1: by the scene).
    int rod_search = -1;
    /// Blocks of single spheres take the force pass's path for spheres (false: the general
    /// path everywhere; the same bits either way, tests/unit/test_pass_path.cpp).
    bool sphere_path = true;

    /// The complete dynamic state (bodies, spheres, contact histories, time) as bytes; restoring
    /// it into a Solver built from the same scene continues bit for bit. Without bodies: the
    /// same less every body, sphere and list (what a distributed run's other processes restore
    /// before the bodies reach them, Domain::distribute).
    std::string save_state(bool with_bodies = true) const;
    void load_state(std::string_view bytes);

    /// What the force pass is compiled for, chosen once per pass from what the scene has
    /// (summary.json's "path"): the normal law, the tangential path (only with friction), the
    /// damping-mass policy, segment geometry (capsules), the wall sweep (only with walls), and
    /// the blocks (neighbor_list.hpp) run so far, those on the spheres' path (every body and
    /// partner a single sphere: no cores, no compound contacts) among them.
    struct PassPath {
        std::string_view law, damping_mass;
        bool friction, capsules, walls;
        long blocks, sphere_blocks;
    };
    PassPath pass_path() const;

    /// The share of a distributed run this solver holds (parallel/domain.hpp; set by
    /// Domain::distribute), or null: the whole scene, one process.
    const Domain<Dim>* domain() const { return domain_; }

  private:
    using NormalTable = NormalLaws::Table;

    Bodies<Dim> bodies_;
    std::vector<Wall<Dim>> walls_;
    NeighborList<Dim> neighbors_;
    NormalTable normal_;                 ///< per material pair, n_mat x n_mat
    std::vector<PairFriction> friction_;  ///< per material pair
    int n_materials_ = 0;
    bool frictional_ = false;
    DampingMassKind damping_mass_ = DampingMassKind::contact;
    Vec gravity_ = Vec::Zero();
    double dt_ = 0.0, t_ = 0.0, t_c_min_ = 0.0, t_c_single_ = 0.0, t_c_compound_ = 0.0, dt_limit_ = 0.0;
    long steps_ = 0;
    // Velocities predicted at the force time (v_{n+1/2} + a_n dt/2), so the dashpot sees a
    // second-order velocity instead of the half-step one.
    std::vector<Vec> v_pred_;
    std::vector<AngVel> w_pred_;
    // With friction, the half-step velocities the bodies drifted with: the springs stretch by
    // what the contact points moved over the step (midpoint rule, second order). Set by every
    // sweep before the force pass, as the predicted ones; not saved.
    std::vector<Vec> v_step_;
    std::vector<AngVel> w_step_;
    bool setting_up_ = false;  ///< compute_forces' pass: the springs keep what they hold
    /// Per body, a bound on the speed of any point of its surface at the force time [m/s]
    /// (|v| + |w| (L/2 + r)); 0 for fixed bodies. Two spheres further apart than their bounds
    /// allow cannot touch within the step's window: the candidate sweep drops them.
    std::vector<double> speed_bound_;
    /// Per body, the part of speed_bound_ that the rotation gives, |w| (L/2 + r) [m/s].
    std::vector<double> spin_bound_;
    ForcePass<Dim> pass_;  ///< blocks, slots, staging, guards and outputs of the force pass
    /// Grids of the exact contact sums (exact_sum.hpp): force [N], and torque and pair moment
    /// [N m]; fixed by the scene (set_sum_grids), so every run of it sums on the same grids.
    SumGrid force_grid_, torque_grid_;
    void set_sum_grids();
    /// After a pass that gave no closing kicks: every mobile body's sums into its force.
    void finish_forces();
    /// Runs `work`; a distributed run times it as phase p of its step.
    template <class Work>
    void in_phase(phase::Phase p, Work&& work);
    std::vector<Vec> ext_force_;
    std::vector<AngVel> ext_torque_;
    int next_id_ = 0;
    std::vector<MaterialSpec> materials_;
    double thickness_ = 0.0;
    Periodic<Dim> periodic_;
    std::vector<Vec> unwrap_;  ///< per body, see unwrap_shift()
    bool virial_on_ = true;    ///< this force pass sums the pair moments
    double target_pressure_ = 0.0, pressure_time_ = 0.0;  ///< [Pa], [s]
    double min_height_ = 0.0;  ///< the pressure control keeps the box at least this high (every controlled length) [m]
    bool pressure_each_axis_ = false;  ///< without shear: each axis by its own normal stress
    /// Wraps the mobile bodies into the box (with their Lees-Edwards velocity jumps).
    void wrap_bodies();
    /// Adds the shear profile's velocity at body b's height to its velocity (mobile bodies).
    void start_on_profile(int b);
    /// Lees-Edwards and the pressure control: the box of the step about to run.
    void advance_box();
    void control_pressure();
    bool has_capsules_ = false;  ///< some primitive is a swept sphere: segment geometry needed
    /// The constructors' phases: the scene's bodies (unless adopting), walls and tables, then
    /// what follows from the bodies (computed, or adopted from built_constants' bytes).
    void build(const Scene& scene, const std::string_view* constants);
    void adopt_constants(std::string_view bytes);
    Vec lo_hint_, hi_hint_;

    /// The solver's own per-body fields, listed once (reorder, save, load), as Bodies' are.
    template <class F>
    void each_solver_body_field(F&& f) {
        f(v_pred_), f(w_pred_), f(v_step_), f(w_step_), f(speed_bound_), f(spin_bound_), f(ext_force_), f(ext_torque_),
            f(unwrap_);
    }
    template <class F>
    void each_solver_body_field(F&& f) const {
        f(v_pred_), f(w_pred_), f(v_step_), f(w_step_), f(speed_bound_), f(spin_bound_), f(ext_force_), f(ext_torque_),
            f(unwrap_);
    }
    void check_guards();
    /// The first mobile body (in index order) gone non-finite or faster than speed_limit: its
    /// message, and its index in `failing` (-1 and "" when none).
    std::string body_guard(int& failing) const;
    std::string overlap_message(long id, double ratio) const;
    /// Moves the moving walls to their pose at time t [s].
    void place_walls(double t);
    /// Whether the lists are rebuilt before the force pass of step `step` for the moving walls:
    /// they are rebuilt at a fixed period of steps (a function of the step number alone, so a
    /// restart rebuilds where the run did), short enough that no wall comes nearer a body by
    /// more than its half skin between builds.
    bool walls_due(long step) const;
    double wall_speed_max_ = 0.0;  ///< the fastest moving wall's speed_max [m/s], 0 with none
    std::vector<int> moving_walls_;  ///< indices of the moving walls (a static mesh costs no step)
    /// Keeps the bodies order[0], order[1], ... (old indices) as the new 0, 1, ...
    void reorder_bodies(const std::vector<int>& order);
    void sort_bodies();
    /// The bodies in cell order (sort_bodies' renumbering): order[k] is the body to put at k.
    std::vector<int> cell_order() const;

    void compute_forces();
    // The phases of step(), see there.
    void drift_body(long m, bool stale, double& vm, double& mv, double& sp);
    bool step_in_one_team();
    bool sweep_then_pass(bool parallel, bool stale);
    void finish_step(bool parallel, bool kicked);
    /// The contact part of a force pass (after prepare_force on every mobile body, the fastest
    /// moving at v_max [m/s]); rebuilds the neighbour lists first when asked. With `kick`, the
    /// pass may also give each body its closing half kick as soon as its force is whole (in
    /// the block sweep that adds the boundary slots: no separate sweep, one barrier less per
    /// step); it returns whether it did, and the pass's kick_bad() holds the guard flag (see
    /// closing_kick).
    /// spin_max [rad/s]: the largest angular speed (for the candidate bound, see ContactSweep).
    bool contact_forces(double v_max, double spin_max, bool rebuild, bool kick = false);
    /// Closing half kick of mobile body b: 0, 1 (faster than speed_limit) or 2 (non-finite).
    double closing_kick(int b);
    /// Wraps the bodies into the periodic box and rebuilds the neighbour lists, when needed.
    void update_neighbors();
    /// The rebuild's last phase: the lists from the bodies as they are, with the walls at
    /// t_walls [s] (and a distributed run's ghost routes cut to what they pair with).
    void build_lists(double t_walls);
    /// The lists the last build made, built again from its reference (every body's centre and
    /// axis there, per body in ref_x and ref_a; the box and walls then; the half skins given to
    /// the lists): for a restart, whose rebuilds then come at the uninterrupted run's steps. The
    /// bodies, box and walls are left as they are now.
    void build_at_reference(const std::vector<Vec>& ref_x, const std::vector<Vec>& ref_a);
    /// Whether the contact pass runs on a thread team (more than one block and thread).
    bool pass_parallel() const;
    /// Sets up a contact pass (one thread, from the lists only), then run_pass (every thread of
    /// the team, or one thread alone) with the fastest body's speed v_max [m/s].
    void begin_pass(bool kick);
    void run_pass(double v_max, double spin_max);
    /// What the contact loop of a pass reads and writes (detail/contact_sweep.hpp).
    PassInputs<Dim> pass_inputs();
    friend class Domain<Dim>;
    Domain<Dim>* domain_ = nullptr;
    /// A distributed run: the step's reductions over the processes (the largest of each).
    void reduce_step(double& v_max, double& over_skin, double& spin, bool& stale) const;
    /// check_guards' message of the body with the lowest id over all processes (or none).
    void check_guards_everywhere(bool local_bad);
    void choose_time_step(const Scene& scene);
    /// The smallest M_c / n over the compound contacts the bodies can form (see
    /// contact_time_compound()) [kg]; 1e300 when none.
    template <class Law>
    double compound_contact_mass(const Law& law, double r_star) const;
};

extern template class Solver<2>;
extern template class Solver<3>;

}  // namespace rodem
