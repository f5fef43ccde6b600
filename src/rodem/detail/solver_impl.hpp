// SPDX-License-Identifier: MIT
// Implementation of Solver<Dim>; included only by instantiate_2d.cpp and instantiate_3d.cpp.
#pragma once
#include <fmt/format.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>

#include "rodem/detail/closing_kick.hpp"
#include "rodem/geometry/segment.hpp"
#include "rodem/io/state_bytes.hpp"
#include "rodem/solver.hpp"
#include "rodem/stress.hpp"
#include "rodem/wall_build.hpp"

namespace rodem {

namespace detail {
/// f(i) for i in [0, n): on the thread team when `parallel`, else plainly (an OpenMP `if` clause
/// still pays for a team on every call, which dominates small scenes).
template <class F>
void for_each(long n, bool parallel, F&& f) {
    if (parallel) {
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; ++i) f(i);
    } else {
        for (long i = 0; i < n; ++i) f(i);
    }
}

/// Like for_each, and returns the largest f(i) (0 if none): a max is exact, so the result does
/// not depend on the threads.
template <class F>
double max_over(long n, bool parallel, F&& f) {
    double m = 0.0;
    if (parallel) {
#pragma omp parallel for schedule(static) reduction(max : m)
        for (long i = 0; i < n; ++i) m = std::max(m, f(i));
    } else {
        for (long i = 0; i < n; ++i) m = std::max(m, f(i));
    }
    return m;
}

template <int Dim>
typename Space<Dim>::Vec to_vec(const Vec3& a) {
    return Space<Dim>::from_array(a.data());
}
template <int Dim>
typename Space<Dim>::AngVel to_angvel(const Vec3& a) {
    return Space<Dim>::angvel_from_array(a.data());
}
}  // namespace detail

template <int Dim>
Solver<Dim>::Solver(const Scene& scene) {
    build(scene, nullptr);
}

template <int Dim>
Solver<Dim>::Solver(const Scene& scene, std::string_view constants) {
    build(scene, &constants);
}

template <int Dim>
void Solver<Dim>::build(const Scene& scene, const std::string_view* constants) {
    const auto& sim = scene.simulation;
    gravity_ = detail::to_vec<Dim>(sim.gravity);
    n_materials_ = static_cast<int>(scene.materials.size());
    const auto& mats = scene.materials;

    // Material-pair tables: each law mixes two materials (Law::mix).
    damping_mass_ = mats.front().damping_mass;
    for (const auto& m : mats) frictional_ = frictional_ || m.friction > 0.0;
    friction_ = pair_table<PairFriction>(mats);
    normal_ = NormalLaws::table(mats);

    materials_ = scene.materials;
    thickness_ = sim.thickness;
    bodies_.first_sphere.push_back(0);
    if (!constants)
        for (const auto& rod : scene.rods) add_body(rod);

    walls_ = make_walls<Dim>(scene.walls);
    for (const auto& w : walls_) {
        if (w.moving && !w.unbounded()) wall_speed_max_ = std::max(wall_speed_max_, w.speed_max);
        if (w.moving) moving_walls_.push_back(w.id);
    }

    // Rods still to come count as present (twice: they will meet each other) while the time
    // step and skin are chosen.
    const int n_scene = bodies_.n_bodies();
    neighbors_.skin_growth = sim.skin_growth;
    double d_min = 1e300;
    if (!constants) {
        for (int copy = 0; copy < 2; ++copy)
            for (const auto& rod : scene.expected_rods) add_body(rod);
        for (const auto& s : bodies_.shape) d_min = std::min(d_min, s.d);
        neighbors_.skin = sim.skin >= 0.0 ? sim.skin : 0.2 * d_min;
        choose_time_step(scene);
        set_sum_grids();
        std::vector<int> expected;
        for (int b = n_scene; b < bodies_.n_bodies(); ++b) expected.push_back(b);
        remove_bodies(expected);
        next_id_ = n_scene;
    } else {
        adopt_constants(*constants);
    }
    if (sim.any_periodic()) {
        std::array<bool, Dim> axes{};
        for (int a = 0; a < Dim; ++a) axes[a] = sim.periodic[a];
        periodic_.axis = axes;
        periodic_.lo = detail::to_vec<Dim>(sim.box_min);
        periodic_.hi = detail::to_vec<Dim>(sim.box_max);
        periodic_.any = true;
        wrap_bodies();
        neighbors_.set_periodic(periodic_);
        if (sim.shear) {
            set_shear(sim.shear_rate, sim.shear_offset);
            for (int b = 0; b < n_scene; ++b)
                if (!scene.rods[b].velocity_given) start_on_profile(b);
        }
        if (sim.pressure > 0.0 && !constants) {
            // Default time of the control: 20 inertial times d sqrt(rho / p) of the thinnest rod.
            const double rho = mats.front().density;
            set_pressure_control(sim.pressure,
                                 sim.pressure_time > 0.0 ? sim.pressure_time : 20.0 * d_min * std::sqrt(rho / sim.pressure),
                                 sim.pressure_each_axis);
        } else if (sim.pressure > 0.0) {
            target_pressure_ = sim.pressure, pressure_each_axis_ = sim.pressure_each_axis;  // (the rest adopted)
        }
    }
    virial_every = scene.output.stress_every;
    compute_forces();
}

template <int Dim>
int Solver<Dim>::add_body(const RodSpec& rod) {
    auto& B = bodies_;
    const auto& mat = materials_[rod.material];
    const RodShape shape = rod.shape();
    const bool capsule = shape.is_capsule();
    const double t = thickness_ > 0.0 ? thickness_ : rod.diameter;
    const MassProperties mp = capsule ? ShapeMass<Dim>::capsule(shape.d, shape.L_core, mat.density, t)
                                      : ShapeMass<Dim>::rod(shape, mat.density, t, rod.mass_properties);
    has_capsules_ = has_capsules_ || shape.is_capsule();
    const int b = B.n_bodies();
    B.id.push_back(next_id_++);
    B.x.push_back(detail::to_vec<Dim>(rod.position));
    B.v.push_back(rod.fixed ? Vec::Zero() : detail::to_vec<Dim>(rod.velocity));
    B.q.push_back(S::orientation_from_axis(detail::to_vec<Dim>(rod.axis)));
    B.inertia.push_back(S::principal_inertia(mp.inertia_perp, mp.inertia_axial));
    B.mass.push_back(mp.mass);
    B.inv_mass.push_back(rod.fixed ? 0.0 : 1.0 / mp.mass);
    B.shape.push_back(shape);
    B.material.push_back(rod.material);
    B.fixed.push_back(rod.fixed);
    B.force.push_back(rod.fixed ? Vec::Zero() : Vec(mp.mass * gravity_));
    B.torque.push_back(S::zero_angvel());
    B.inv_inertia_world.push_back(S::zero_inv_inertia());
    B.update_inverse_inertia(b);
    const AngVel w0 = rod.fixed ? S::zero_angvel() : detail::to_angvel<Dim>(rod.angular_velocity);
    B.l.push_back(S::angular_momentum(B.q[b], B.inertia[b], w0));
    B.w.push_back(w0);
    for (int k = 0; k < shape.N; ++k) {
        B.sphere_x.push_back(Vec::Zero());
        B.sphere_r.push_back(shape.r());
        B.sphere_offset.push_back(capsule ? 0.0 : shape.offset(k));
        B.sphere_half_length.push_back(0.5 * shape.L_core);
        B.sphere_body.push_back(b);
    }
    B.a.push_back(Vec::Zero());
    B.first_sphere.push_back(B.n_spheres());
    B.update_spheres(b);
    if (!rod.fixed) B.mobile.push_back(b);
    v_pred_.push_back(B.v[b]);
    w_pred_.push_back(w0);
    v_step_.push_back(B.v[b]);
    w_step_.push_back(w0);
    speed_bound_.push_back(0.0);  // (set by every force pass for a mobile body)
    spin_bound_.push_back(0.0);
    ext_force_.push_back(Vec::Zero());
    ext_torque_.push_back(S::zero_angvel());
    unwrap_.push_back(Vec::Zero());
    if (periodic_.shear && !rod.velocity_given) start_on_profile(b);  // (a body poured during the run)
    if (domain_) {
        // Every process adds it; outside its box it is a ghost until the rebuild that the added
        // body calls for shares the bodies out again.
        if (!domain_->owns(B.x[b])) {
            B.fixed[b] = rod.fixed ? 3 : 2;
            if (!rod.fixed) B.mobile.pop_back();
        }
        neighbors_.invalidate();
    } else if (incremental_insertion)
        neighbors_.add_body(B, b, walls_, t_);
    else
        neighbors_.invalidate();
    return b;
}

template <int Dim>
void Solver<Dim>::remove_bodies(const std::vector<int>& indices) {
    if (indices.empty()) return;
    std::vector<char> gone(bodies_.n_bodies(), 0);
    for (int b : indices) gone[b] = 1;
    std::vector<int> order;
    for (int b = 0; b < bodies_.n_bodies(); ++b)
        if (!gone[b]) order.push_back(b);
    reorder_bodies(order);
    // A distributed run's ghost routes name bodies by index: the bodies are shared out afresh
    // (every process rebuilds when one does).
    if (domain_) neighbors_.invalidate();
}

template <int Dim>
void Solver<Dim>::reorder_bodies(const std::vector<int>& order) {
    pass_.forget_lists();  // (its slots name bodies by the old indices)
    std::vector<int> new_sphere;
    bodies_.reorder(order, new_sphere);
    auto gather = [&](auto& field) {
        std::decay_t<decltype(field)> out;
        out.reserve(order.size());
        for (int b : order) out.push_back(field[b]);
        field = std::move(out);
    };
    each_solver_body_field([&](auto& field) { gather(field); });
    neighbors_.remap(new_sphere);
}

template <int Dim>
void Solver<Dim>::sort_bodies() {
    if (bodies_.n_bodies() >= 2) reorder_bodies(cell_order());
}

template <int Dim>
std::vector<int> Solver<Dim>::cell_order() const {
    const auto& B = bodies_;
    const int nb = B.n_bodies();
    std::vector<int> order(nb);
    if (nb < 2) {
        std::iota(order.begin(), order.end(), 0);
        return order;
    }
    double r_max = 0.0;
    for (int k = 0; k < B.n_spheres(); ++k) r_max = std::max(r_max, B.sphere_r[k]);
    const double h = 2.0 * r_max + neighbors_.skin;
    Vec lo = B.x[0], hi = B.x[0];
    for (int b = 0; b < nb; ++b) lo = lo.cwiseMin(B.x[b]), hi = hi.cwiseMax(B.x[b]);
    std::array<long, Dim> dims{};
    for (int a = 0; a < Dim; ++a) dims[a] = static_cast<long>((hi[a] - lo[a]) / h) + 1;
    std::vector<std::pair<long, int>> key(nb);
    for (int b = 0; b < nb; ++b) {
        long idx = 0;
        for (int a = Dim - 1; a >= 0; --a)
            idx = idx * dims[a] + std::clamp(static_cast<long>((B.x[b][a] - lo[a]) / h), 0L, dims[a] - 1);
        key[b] = {idx, b};
    }
    std::sort(key.begin(), key.end());
    for (int b = 0; b < nb; ++b) order[b] = key[b].second;
    return order;
}

template <int Dim>
bool Solver<Dim>::overlaps_anything(const Vec& x, const Vec& a, double h, double r, double gap) {
    if (neighbors_.any_within(bodies_, x, a, h, r + gap)) return true;
    for (const auto& w : walls_) {
        if (!w.active(t_)) continue;
        Vec n;
        const double o = h == 0.0 ? w.overlap(x, r, n) : w.core_overlap(Vec(x - h * a), Vec(2.0 * h * a), r);
        if (o > -gap) return true;
    }
    return false;
}

template <int Dim>
void Solver<Dim>::set_external_load(int b, const Vec& f, const AngVel& torque) {
    ext_force_[b] = f;
    ext_torque_[b] = torque;
}

template <int Dim>
void Solver<Dim>::set_inertia(int b, const typename S::Inertia& inertia) {
    auto& B = bodies_;
    const AngVel w = B.w[b];
    B.inertia[b] = inertia;
    B.update_inverse_inertia(b);
    B.l[b] = S::angular_momentum(B.q[b], inertia, w);
}

// Per-body pieces of the step, shared by step() and compute_forces() so both give the same bits.
namespace detail {
/// Velocities predicted at the force time (and, with friction, the half-step ones kept for the
/// springs), the speed of the body's end sphere centres for the reject margin (returned), the
/// bound on its surface speed, its angular speed (spin), and the force reset to the body's own
/// loads.
template <int Dim, class B_, class V_, class W_, class E_, class T_>
[[gnu::always_inline]] inline double prepare_force(B_& B, int b, double h, const typename Space<Dim>::Vec& gravity,
                                                   V_& v_pred, W_& w_pred, V_* v_step, W_* w_step,
                                                   std::vector<double>& speed_bound, std::vector<double>& spin_bound,
                                                   double& spin, const E_& ext_force, const T_& ext_torque) {
    using S = Space<Dim>;
    using AngVel = typename S::AngVel;
    // (Locals: the stores below may alias the bodies' arrays for the compiler.)
    const typename S::Vec v = B.v[b];
    const AngVel l = B.l[b];
    const auto& inv_i = B.inv_inertia_world[b];
    const typename S::Vec vp = v + (h * B.inv_mass[b]) * B.force[b];
    const AngVel wp = S::apply(inv_i, AngVel(l + h * B.torque[b]));
    v_pred[b] = vp, w_pred[b] = wp;
    if (v_step) (*v_step)[b] = v, (*w_step)[b] = S::apply(inv_i, l);
    const double lever = 0.5 * B.shape[b].L();
    const double w_norm = std::sqrt(S::dot(wp, wp));
    const double v_norm = vp.norm();
    const double speed = v_norm + w_norm * lever;
    spin_bound[b] = w_norm * (lever + B.shape[b].r());
    speed_bound[b] = v_norm + spin_bound[b];
    spin = std::max(spin, w_norm);
    B.force[b] = B.mass[b] * gravity + ext_force[b];
    B.torque[b] = ext_torque[b];
    return speed;
}
}  // namespace detail

// One step, in phases: the box and walls move to the step's end, every body is kicked, drifted,
// rotated and prepared for the force pass (drift_body), the force pass runs (with the closing
// kicks where it can give them), then the closing kicks and the guards (finish_step).
template <int Dim>
void Solver<Dim>::step() {
    const TeamGovernor::Step team_of_step(team);
    const bool parallel = parallel_sweeps();
    advance_box();
    const bool control = target_pressure_ > 0.0 && (steps_ + 1) % pressure_every == 0;
    virial_on_ = control || (virial_every > 0 && (steps_ + 1) % virial_every == 0);
    place_walls(t_ + dt_);
    const bool stale = neighbors_.stale(bodies_) || walls_due(steps_ + 1);
    t_ += dt_;  // (the sweep does not read the time; the force pass does)
    // The closing kick is given in the contact pass when it can; a non-finite or too fast body
    // raises the flag (the max), and then check_guards finds and names it.
    const bool kicked =
        parallel && !stale && pass_parallel() && !domain_ ? step_in_one_team() : sweep_then_pass(parallel, stale);
    finish_step(parallel, kicked);
    if (control) control_pressure();
}

// Kick, drift, rotate, and prepare the force pass of mobile body m: raises vm to the fastest
// body's speed (reject margin), mv to the furthest moved beyond its half skin (a rebuild when
// positive; not tracked when the lists are stale anyway) and sp to the largest angular speed.
template <int Dim>
[[gnu::always_inline]] inline void Solver<Dim>::drift_body(long m, bool stale, double& vm, double& mv, double& sp) {
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    const int b = B.mobile[m];
    B.v[b] += (h * B.inv_mass[b]) * B.force[b];
    B.l[b] += h * B.torque[b];
    B.x[b] += dt_ * B.v[b];
    if (B.shape[b].is_sphere()) {
        // A sphere: isotropic inertia, so its world inverse inertia never changes and its
        // orientation has no effect on any force (not tracked; its axis stays as given).
        B.sphere_x[B.first_sphere[b]] = B.x[b];
    } else {
        S::free_rotate(B.q[b], B.l[b], B.inertia[b], dt_);
        B.update_inverse_inertia(b);
        B.update_spheres(b);
    }
    auto* const v_step = frictional_ ? &v_step_ : nullptr;
    auto* const w_step = frictional_ ? &w_step_ : nullptr;
    vm = std::max(vm, detail::prepare_force<Dim>(B, b, h, gravity_, v_pred_, w_pred_, v_step, w_step, speed_bound_,
                                                 spin_bound_, sp, ext_force_, ext_torque_));
    if (!stale) mv = std::max(mv, neighbors_.excess(B, b));
}

// While the lists hold, one thread team for the whole step: the sweep, then the contact pass
// with the closing kick, joined by barriers only. Each team start wakes the sleeping threads,
// which costs tens of microseconds here: too much for short steps.
template <int Dim>
bool Solver<Dim>::step_in_one_team() {
    const long n_mobile = static_cast<long>(bodies_.mobile.size());
    double over_skin = -std::numeric_limits<double>::infinity();
    double v_max = 0.0, spin = 0.0;
    bool rebuild = false;
    begin_pass(true);  // (depends on the lists only; redone after a rebuild)
#pragma omp parallel
    {
#pragma omp for schedule(static) reduction(max : v_max, over_skin, spin)
        for (long m = 0; m < n_mobile; ++m) drift_body(m, false, v_max, over_skin, spin);
        // After the loop's barrier every thread reads the same reduced values.
        if (over_skin > 0.0) {
#pragma omp single nowait
            rebuild = true;
        } else {
            run_pass(v_max, spin);
        }
    }
    if (rebuild) return contact_forces(v_max, spin, true, true);
    finish_forces();
    return pass_.kicked();
}

// The sweep on its own (a team of its own, or one thread), a distributed run's reductions and
// ghost refresh, then the force pass with a rebuild first where one is due.
template <int Dim>
bool Solver<Dim>::sweep_then_pass(bool parallel, bool stale) {
    const long n_mobile = static_cast<long>(bodies_.mobile.size());
    double over_skin = -std::numeric_limits<double>::infinity();
    double v_max = 0.0, spin = 0.0;
    in_phase(phase::sweep, [&] {
        if (parallel) {
#pragma omp parallel for schedule(static) reduction(max : v_max, over_skin, spin)
            for (long m = 0; m < n_mobile; ++m) drift_body(m, stale, v_max, over_skin, spin);
        } else {
            for (long m = 0; m < n_mobile; ++m) drift_body(m, stale, v_max, over_skin, spin);
        }
    });
    if (domain_) domain_->timed(phase::reduce, [&] { reduce_step(v_max, over_skin, spin, stale); });
    const bool rebuild = stale || over_skin > 0.0;
    // (A rebuild shares the bodies out afresh.)
    if (domain_ && !rebuild) domain_->timed(phase::refresh, [&] { domain_->refresh(*this); });
    return contact_forces(v_max, spin, rebuild, true);
}

// The closing kicks the pass did not give, the step count, the guards.
template <int Dim>
void Solver<Dim>::finish_step(bool parallel, bool kicked) {
    auto& B = bodies_;
    // (A rebuild of a distributed run may have shared the bodies out afresh: the mobile ones now.)
    const long n_kicked = static_cast<long>(B.mobile.size());
    double bad =
        kicked ? pass_.kick_bad() : detail::max_over(n_kicked, parallel, [&](long m) { return closing_kick(B.mobile[m]); });
    if (kicked && domain_) {
        const auto& later = domain_->kicked_later();
        bad = std::max(bad, detail::max_over(static_cast<long>(later.size()), parallel,
                                             [&](long m) { return closing_kick(later[m]); }));
    }
    ++steps_;
    if (domain_)
        domain_->timed(phase::reduce,
                       [&] { check_guards_everywhere(bad > 0.0 || pass_.max_overlap_ratio() > overlap_limit); });
    else if (bad > 0.0 || pass_.max_overlap_ratio() > overlap_limit)
        check_guards();
}

template <int Dim>
[[gnu::always_inline]] inline double Solver<Dim>::closing_kick(int b) {
    return detail::closing_kick(bodies_, b, 0.5 * dt_, speed_limit);
}

template <int Dim>
void Solver<Dim>::compute_forces() {
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    const long n_mobile = static_cast<long>(B.mobile.size());
    double v_max = 0.0, spin = 0.0;
    place_walls(t_);
    for (long m = 0; m < n_mobile; ++m)  // (rare: at construction and set-up)
        v_max = std::max(v_max, detail::prepare_force<Dim>(B, B.mobile[m], h, gravity_, v_pred_, w_pred_, &v_step_,
                                                           &w_step_, speed_bound_, spin_bound_, spin, ext_force_,
                                                           ext_torque_));
    // No step has moved the bodies (or the walls): the springs keep what they hold.
    struct SetUp {
        bool& on;
        ~SetUp() { on = false; }
    } set_up{setting_up_ = true};
    contact_forces(v_max, spin, neighbors_.needs_rebuild(B));
}

template <int Dim>
void Solver<Dim>::place_walls(double t) {
    // The triangles of a mesh share one motion: its pose is computed once.
    int spec = -1;
    typename Motion<Dim>::Mat r = Motion<Dim>::Mat::Identity();
    Vec c = Vec::Zero();
    for (int k : moving_walls_) {
        auto& w = walls_[k];
        if (w.spec != spec) spec = w.spec, r = w.motion.rotation(t), c = w.motion.center_at(t);
        w.place(r, c);
    }
}

template <int Dim>
bool Solver<Dim>::walls_due(long step) const {
    if (!(wall_speed_max_ > 0.0)) return false;
    // A wall may come 0.4 skin closer between builds: every body's half skin is at least skin / 2.
    const double steps = std::floor(0.4 * neighbors_.skin / (wall_speed_max_ * dt_));
    const long every = steps >= 1.0 ? (steps < 1e15 ? static_cast<long>(steps) : 1000000000000000L) : 1;
    return step % every == 0;
}

template <int Dim>
void Solver<Dim>::update_neighbors() {
    auto& B = bodies_;
    // A body gone non-finite (an unstable run) cannot be binned: name it before the grid is built.
    // (Every process of a distributed run names the same body, the lowest id.)
    double bad_id = std::numeric_limits<double>::infinity();
    for (int k = 0; k < B.n_spheres() && !std::isfinite(bad_id); ++k)
        if (!B.sphere_x[k].allFinite()) bad_id = B.id[B.sphere_body[k]];
    if (domain_) bad_id = domain_->comm().min(bad_id);
    if (std::isfinite(bad_id))
        throw SimulationError(fmt::format("body {} at t = {:.9g} s (step {}): non-finite position",
                                          static_cast<long>(bad_id), t_, steps_));
    // Neighbours close in memory: renumber the bodies in cell order now and then (large scenes;
    // a distributed run's processes at every share, Domain::share).
    if (!domain_ && B.n_spheres() >= sort_threshold && neighbors_.n_builds % sort_every == 0) sort_bodies();
    if (periodic_.any) {
        periodic_.reduce_offset();  // (the lists about to be built fix the images' meaning)
        neighbors_.set_box(periodic_);
        wrap_bodies();
    }
    // Lists of springs alone (a restart) cannot count each body's crowding partners: their
    // first build takes the ungrown skins, and a second at once the grown ones.
    const bool blind = neighbors_.springs_alone();
    if (domain_) domain_->redistribute(*this);
    build_lists(t_);
    if (blind) update_neighbors();
}

template <int Dim>
void Solver<Dim>::build_lists(double t_walls) {
    neighbors_.block_contacts = block_contacts;
    neighbors_.rod_search = rod_search;
    neighbors_.build(bodies_, walls_, t_walls);
    if (domain_) domain_->prune_ghosts(*this);
}

template <int Dim>
void Solver<Dim>::build_at_reference(const std::vector<Vec>& ref_x, const std::vector<Vec>& ref_a) {
    auto& B = bodies_;
    // The poses of the reference build, their spheres placed as the drift placed them then.
    std::vector<Vec> x = ref_x, a = ref_a, sphere_x = B.sphere_x;
    std::swap(x, B.x), std::swap(a, B.a);
    for (int b = 0; b < B.n_bodies(); ++b)
        for (int k = B.first_sphere[b]; k < B.first_sphere[b + 1]; ++k)
            B.sphere_x[k] = B.shape[b].is_sphere() ? B.x[b] : Vec(B.x[b] + B.sphere_offset[k] * B.a[b]);
    // Its box (the lists' images and cells) and walls.
    const double t_build = neighbors_.built_t;
    Periodic<Dim> box = periodic_;
    box.hi = neighbors_.built_hi, box.offset = neighbors_.built_offset;
    if (periodic_.any) neighbors_.set_box(box);
    place_walls(t_build);
    const long n_builds = neighbors_.n_builds;  // (the same build, not one more)
    build_lists(t_build);
    neighbors_.n_builds = n_builds;
    std::swap(x, B.x), std::swap(a, B.a), std::swap(sphere_x, B.sphere_x);
    if (periodic_.any) neighbors_.set_box(periodic_);
    place_walls(t_);
}

template <int Dim>
bool Solver<Dim>::contact_forces(double v_max, double spin_max, bool rebuild, bool kick) {
    if (rebuild) {
        in_phase(phase::rebuild, [&] { update_neighbors(); });
        v_max += periodic_.image_speed();  // (a body wrapped across the sheared faces changed speed)
    }
    // (A distributed run's bodies with ghosts elsewhere are whole only once the ghosts' shares
    // came back: their kicks wait, Domain::kick_later.)
    begin_pass(kick);
    in_phase(phase::pass, [&] {
        if (pass_parallel()) {
#pragma omp parallel
            run_pass(v_max, spin_max);
        } else {
            run_pass(v_max, spin_max);
        }
    });
    if (domain_) domain_->timed(phase::forces_back, [&] { domain_->return_forces(*this); });
    finish_forces();
    if (domain_ && virial_on_) pass_.set_pair_virial(domain_->sum(pass_.pair_virial_sum()));
    return pass_.kicked();
}

template <int Dim>
template <class Work>
void Solver<Dim>::in_phase(phase::Phase p, Work&& work) {
    if (domain_)
        domain_->timed(p, work);
    else
        work();
}

template <int Dim>
void Solver<Dim>::finish_forces() {
    if (pass_.kicked()) {  // (each body was finished before its kick, but those whose kick waited)
        if (domain_)
            for (int b : domain_->kicked_later()) pass_.finish(bodies_, b);
        return;
    }
    const auto& mobile = bodies_.mobile;
    detail::for_each(static_cast<long>(mobile.size()), parallel_sweeps(),
                     [&](long m) { pass_.finish(bodies_, mobile[m]); });
}

template <int Dim>
double Solver<Dim>::kinetic_energy() const {
    const auto& B = bodies_;
    double e = 0.0;
    for (int b : B.mobile) e += 0.5 * B.mass[b] * B.v[b].squaredNorm() + 0.5 * S::dot(B.w[b], B.l[b]);
    return e;
}

template <int Dim>
typename Solver<Dim>::Vec Solver<Dim>::linear_momentum() const {
    Vec p = Vec::Zero();
    for (int b : bodies_.mobile) p += bodies_.mass[b] * bodies_.v[b];
    return p;
}

template <int Dim>
typename Solver<Dim>::AngVel Solver<Dim>::angular_momentum() const {
    AngVel l = S::zero_angvel();
    for (int b : bodies_.mobile) l += bodies_.l[b] + S::cross(bodies_.x[b], Vec(bodies_.mass[b] * bodies_.v[b]));
    return l;
}

}  // namespace rodem

#include "rodem/detail/force_pass_impl.hpp"
#include "rodem/detail/guards_impl.hpp"
#include "rodem/parallel/domain.hpp"
#include "rodem/detail/solver_state_impl.hpp"
#include "rodem/detail/time_step_impl.hpp"
#include "rodem/detail/periodic_box_impl.hpp"
