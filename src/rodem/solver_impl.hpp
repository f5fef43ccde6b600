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

#include "rodem/geometry/segment.hpp"
#include "rodem/io/state_bytes.hpp"
#include "rodem/solver.hpp"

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
    if constexpr (Dim == 3)
        return {a[0], a[1], a[2]};
    else
        return a[2];
}
}  // namespace detail

template <int Dim>
Solver<Dim>::Solver(const Scene& scene) {
    const auto& sim = scene.simulation;
    gravity_ = detail::to_vec<Dim>(sim.gravity);
    n_materials_ = static_cast<int>(scene.materials.size());
    const auto& mats = scene.materials;

    // Material-pair tables: series springs, geometric means for e and mu.
    damping_mass_ = mats.front().damping_mass;
    friction_.resize(n_materials_ * n_materials_);
    for (const auto& m : mats) frictional_ = frictional_ || m.friction > 0.0;
    auto pair_e = [&](int a, int b) { return std::sqrt(mats[a].restitution * mats[b].restitution); };
    auto kt_default = [&](const MaterialSpec& m) {
        if (m.tangential_stiffness_ratio >= 0.0) return m.tangential_stiffness_ratio;
        return m.contact == NormalLawKind::linear ? 2.0 / 7.0 : 2.0 * (1 - m.poisson_ratio) / (2 - m.poisson_ratio);
    };
    for (int a = 0; a < n_materials_; ++a)
        for (int b = 0; b < n_materials_; ++b) {
            auto& f = friction_[a * n_materials_ + b];
            f.mu = std::sqrt(mats[a].friction * mats[b].friction);
            f.kt_ratio = 0.5 * (kt_default(mats[a]) + kt_default(mats[b]));
            f.gt_ratio = 0.5 * (mats[a].tangential_damping_ratio + mats[b].tangential_damping_ratio);
        }
    if (mats.front().contact == NormalLawKind::linear) {
        std::vector<LinearDashpot> t(n_materials_ * n_materials_);
        for (int a = 0; a < n_materials_; ++a)
            for (int b = 0; b < n_materials_; ++b) {
                const double k = 2.0 / (1.0 / mats[a].stiffness + 1.0 / mats[b].stiffness);
                t[a * n_materials_ + b] = LinearDashpot::from_restitution(k, pair_e(a, b));
            }
        normal_ = std::move(t);
    } else {
        std::vector<Hertz> t(n_materials_ * n_materials_);
        for (int a = 0; a < n_materials_; ++a)
            for (int b = 0; b < n_materials_; ++b) {
                auto c = [&](int m) { return (1 - mats[m].poisson_ratio * mats[m].poisson_ratio) / mats[m].youngs_modulus; };
                t[a * n_materials_ + b] = Hertz::from_restitution(1.0 / (c(a) + c(b)), pair_e(a, b));
            }
        normal_ = std::move(t);
    }

    materials_ = scene.materials;
    thickness_ = sim.thickness;
    bodies_.first_sphere.push_back(0);
    for (const auto& rod : scene.rods) add_body(rod);

    for (const auto& ws : scene.walls) {
        Wall<Dim> w;
        w.id = static_cast<int>(walls_.size());
        w.material = ws.material;
        w.remove_at = ws.remove_at;
        if (ws.type == WallKind::plane) {
            w.kind = Wall<Dim>::plane;
            w.point = detail::to_vec<Dim>(ws.point);
            w.normal = detail::to_vec<Dim>(ws.normal).normalized();
        } else {
            w.kind = Wall<Dim>::polygon;
            for (const auto& v : ws.vertices) w.vertices.push_back(detail::to_vec<Dim>(v));
            w.point = w.vertices[0];
            if constexpr (Dim == 3) {
                Vec nrm = Vec::Zero();  // Newell's normal: the vertex order sets its sign
                for (std::size_t k = 0; k < w.vertices.size(); ++k)
                    nrm += w.vertices[k].cross(w.vertices[(k + 1) % w.vertices.size()]);
                w.normal = nrm.normalized();
            } else {
                const Vec ab = w.vertices[1] - w.vertices[0];
                w.normal = Vec(-ab.y(), ab.x()).normalized();
            }
        }
        walls_.push_back(std::move(w));
    }
    mark_seams(walls_);

    // Rods still to come count as present (twice: they will meet each other) while the time
    // step and skin are chosen.
    const int n_scene = bodies_.n_bodies();
    for (int copy = 0; copy < 2; ++copy)
        for (const auto& rod : scene.expected_rods) add_body(rod);
    double d_min = 1e300;
    for (const auto& s : bodies_.shape) d_min = std::min(d_min, s.d);
    neighbors_.skin = sim.skin >= 0.0 ? sim.skin : 0.2 * d_min;
    neighbors_.skin_growth = sim.skin_growth;
    choose_time_step(scene);
    std::vector<int> expected;
    for (int b = n_scene; b < bodies_.n_bodies(); ++b) expected.push_back(b);
    remove_bodies(expected);
    next_id_ = n_scene;
    compute_forces();
}

template <int Dim>
int Solver<Dim>::add_body(const RodSpec& rod) {
    auto& B = bodies_;
    const auto& mat = materials_[rod.material];
    const bool capsule = rod.model == RodModel::spherocylinder;
    RodShape shape{capsule ? 1 : rod.spheres, rod.diameter, rod.spheres > 1 ? rod.spacing : rod.diameter,
                   capsule ? rod.length : 0.0};
    const double t = thickness_ > 0.0 ? thickness_ : rod.diameter;
    MassProperties mp;
    if (capsule) {
        if constexpr (Dim == 3)
            mp = capsule_mass_properties_3d(rod.diameter, rod.length, mat.density);
        else
            mp = capsule_mass_properties_2d(rod.diameter, rod.length, mat.density, t);
    } else {
        mp = rod_mass_properties<Dim>(shape, mat.density, t, rod.mass_properties);
    }
    has_capsules_ = has_capsules_ || shape.is_capsule();
    const int b = B.n_bodies();
    B.id.push_back(next_id_++);
    B.x.push_back(detail::to_vec<Dim>(rod.position));
    B.v.push_back(rod.fixed ? Vec::Zero() : detail::to_vec<Dim>(rod.velocity));
    B.q.push_back(S::orientation_from_axis(detail::to_vec<Dim>(rod.axis)));
    if constexpr (Dim == 3)
        B.inertia.emplace_back(mp.inertia_perp, mp.inertia_perp, mp.inertia_axial);
    else
        B.inertia.push_back(mp.inertia_perp);
    B.mass.push_back(mp.mass);
    B.inv_mass.push_back(rod.fixed ? 0.0 : 1.0 / mp.mass);
    B.shape.push_back(shape);
    B.material.push_back(rod.material);
    B.fixed.push_back(rod.fixed);
    B.force.push_back(rod.fixed ? Vec::Zero() : Vec(mp.mass * gravity_));
    B.torque.push_back(S::zero_angvel());
    B.inv_inertia_world.push_back(Bodies<Dim>::zero_inv_inertia());
    B.update_inverse_inertia(b);
    const AngVel w0 = rod.fixed ? S::zero_angvel() : detail::to_angvel<Dim>(rod.angular_velocity);
    if constexpr (Dim == 3) {
        const Eigen::Matrix3d r = B.q[b].toRotationMatrix();
        B.l.push_back(r * B.inertia[b].asDiagonal() * r.transpose() * w0);
    } else {
        B.l.push_back(B.inertia[b] * w0);
    }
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
    speed_bound_.push_back(0.0);  // (set by every force pass for a mobile body)
    spin_bound_.push_back(0.0);
    ext_force_.push_back(Vec::Zero());
    ext_torque_.push_back(S::zero_angvel());
    if (incremental_insertion)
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
}

template <int Dim>
void Solver<Dim>::reorder_bodies(const std::vector<int>& order) {
    auto& B = bodies_;
    std::vector<int> new_sphere(B.n_spheres(), -1);
    Bodies<Dim> N;
    N.first_sphere.push_back(0);
    std::vector<Vec> vp, ef;
    std::vector<AngVel> wp, et;
    std::vector<double> sb, spb;
    for (int b : order) {
        const int nb = N.n_bodies();
        N.id.push_back(B.id[b]);
        N.x.push_back(B.x[b]);
        N.v.push_back(B.v[b]);
        N.q.push_back(B.q[b]);
        N.l.push_back(B.l[b]);
        N.w.push_back(B.w[b]);
        N.force.push_back(B.force[b]);
        N.torque.push_back(B.torque[b]);
        N.mass.push_back(B.mass[b]);
        N.inv_mass.push_back(B.inv_mass[b]);
        N.inertia.push_back(B.inertia[b]);
        N.inv_inertia_world.push_back(B.inv_inertia_world[b]);
        N.shape.push_back(B.shape[b]);
        N.material.push_back(B.material[b]);
        N.fixed.push_back(B.fixed[b]);
        N.a.push_back(B.a[b]);
        for (int k = B.first_sphere[b]; k < B.first_sphere[b + 1]; ++k) {
            new_sphere[k] = N.n_spheres();
            N.sphere_x.push_back(B.sphere_x[k]);
            N.sphere_r.push_back(B.sphere_r[k]);
            N.sphere_offset.push_back(B.sphere_offset[k]);
            N.sphere_half_length.push_back(B.sphere_half_length[k]);
            N.sphere_body.push_back(nb);
        }
        N.first_sphere.push_back(N.n_spheres());
        if (!B.fixed[b]) N.mobile.push_back(nb);
        vp.push_back(v_pred_[b]);
        wp.push_back(w_pred_[b]);
        sb.push_back(speed_bound_[b]);
        spb.push_back(spin_bound_[b]);
        ef.push_back(ext_force_[b]);
        et.push_back(ext_torque_[b]);
    }
    B = std::move(N);
    v_pred_ = std::move(vp);
    w_pred_ = std::move(wp);
    speed_bound_ = std::move(sb);
    spin_bound_ = std::move(spb);
    ext_force_ = std::move(ef);
    ext_torque_ = std::move(et);
    neighbors_.remap(new_sphere);
}

template <int Dim>
void Solver<Dim>::sort_bodies() {
    const auto& B = bodies_;
    const int nb = B.n_bodies();
    if (nb < 2) return;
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
    std::vector<int> order(nb);
    for (int b = 0; b < nb; ++b) order[b] = key[b].second;
    reorder_bodies(order);
}

template <int Dim>
bool Solver<Dim>::overlaps_anything(const Vec& x, double r, double gap) {
    if (neighbors_.any_sphere_within(bodies_, x, r + gap)) return true;
    for (const auto& w : walls_) {
        if (!w.active(t_)) continue;
        Vec n;
        if (w.overlap(x, r, n) > -gap) return true;
    }
    return false;
}

template <int Dim>
void Solver<Dim>::set_periodic(const std::array<bool, Dim>& periodic, const Vec& lo, const Vec& hi) {
    periodic_.axis = periodic;
    periodic_.lo = lo;
    periodic_.hi = hi;
    periodic_.any = false;
    for (bool p : periodic) periodic_.any = periodic_.any || p;
    for (int b = 0; b < bodies_.n_bodies(); ++b) {
        periodic_.wrap(bodies_.x[b]);
        bodies_.update_spheres(b);
    }
    neighbors_.set_periodic(periodic_);
    compute_forces();
}

template <int Dim>
void Solver<Dim>::set_external_load(int b, const Vec& f, const AngVel& torque) {
    ext_force_[b] = f;
    ext_torque_[b] = torque;
}

template <int Dim>
void Solver<Dim>::check_guards() {
    const auto& B = bodies_;
    for (int b : B.mobile) {
        const double v2 = B.v[b].squaredNorm();
        const bool finite = B.x[b].allFinite() && std::isfinite(v2) && std::isfinite(S::dot(B.l[b], B.l[b]));
        if (!finite || v2 > speed_limit * speed_limit)
            throw SimulationError(fmt::format(
                "body {} at t = {:.9g} s (step {}): {}", B.id[b], t_, steps_,
                finite ? fmt::format("speed {:.4g} m/s exceeds the bound {:.4g} m/s", std::sqrt(v2), speed_limit)
                       : std::string("non-finite position, velocity or angular momentum")));
    }
    if (max_overlap_ratio_ > overlap_limit)
        throw SimulationError(fmt::format("body {} at t = {:.9g} s (step {}): overlap {:.3g} of the diameter exceeds "
                                          "the limit {:.3g} (time step too large or bodies inserted overlapping)",
                                          max_overlap_body_ >= 0 ? B.id[max_overlap_body_] : -1, t_, steps_,
                                          max_overlap_ratio_, overlap_limit));
}

template <int Dim>
void Solver<Dim>::choose_time_step(const Scene& scene) {
    const auto& B = bodies_;
    const auto& sim = scene.simulation;
    // Speed for Hertz: the fastest surface point now, or what gravity can give across the scene.
    double v_est = sim.impact_velocity;
    if (v_est <= 0.0) {
        Vec lo = Vec::Constant(1e300), hi = Vec::Constant(-1e300);
        for (int b = 0; b < B.n_bodies(); ++b) {
            const double lever = 0.5 * B.shape[b].L() + B.shape[b].r();
            v_est = std::max(v_est, B.v[b].norm() + std::sqrt(S::dot(B.w[b], B.w[b])) * lever);
            lo = lo.cwiseMin(B.x[b]);
            hi = hi.cwiseMax(B.x[b]);
        }
        for (const auto& w : walls_)
            for (const auto& p : w.vertices) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        const double extent = B.n_bodies() ? (hi - lo).norm() : 0.0;
        v_est = std::max({v_est, std::sqrt(2.0 * gravity_.norm() * extent), 1e-3});
    }
    // The lightest contact: the effective mass at a rod's end hit sideways, 1/(1/M + (L/2)^2/I),
    // halved when it can meet another mobile body.
    double m_contact = 1e300, r_min = 1e300;
    int n_mobile = 0;
    // used: materials of mobile bodies; partner: what they can touch (walls, fixed bodies, and
    // each other when there are two or more).
    std::vector<char> used(n_materials_, 0), partner(n_materials_, 0);
    for (const auto& w : walls_) partner[w.material] = 1;
    for (int b = 0; b < B.n_bodies(); ++b) {
        if (B.fixed[b]) partner[B.material[b]] = 1;
        r_min = std::min(r_min, B.shape[b].r());
        if (B.fixed[b]) continue;
        ++n_mobile;
        used[B.material[b]] = 1;
        double i_perp;
        if constexpr (Dim == 3)
            i_perp = B.inertia[b][0];
        else
            i_perp = B.inertia[b];
        const double lever = 0.5 * B.shape[b].L();
        m_contact = std::min(m_contact, 1.0 / (1.0 / B.mass[b] + lever * lever / i_perp));
    }
    if (n_mobile >= 2) {
        m_contact *= 0.5;
        for (int b : B.mobile) partner[B.material[b]] = 1;
    }
    t_c_min_ = 1e300;
    double stable_fraction = 1.0;
    std::visit(
        [&](const auto& table) {
            using Law = typename std::decay_t<decltype(table)>::value_type;
            stable_fraction = Law::stable_fraction;
            for (int a = 0; a < n_materials_; ++a)
                for (int c = 0; c < n_materials_; ++c) {
                    if (!used[a] || !partner[c]) continue;
                    const auto& law = table[a * n_materials_ + c];
                    t_c_min_ = std::min(t_c_min_, law.contact_time(m_contact, v_est, 0.5 * r_min));
                }
        },
        normal_);
    // The limit measured by the stability map (verification/stability), per law.
    dt_limit_ = stable_fraction * t_c_min_;
    if (sim.time_step > 0.0) {
        dt_ = sim.time_step;
        if (dt_ > dt_limit_ && !scene.allow_unstable)
            scene.fail(sim.line_time_step, "simulation.time_step",
                       fmt::format("{:.4g} s exceeds the stability limit {:.4g} s ({} x the shortest contact time "
                                   "{:.4g} s); use --allow-unstable to run anyway",
                                   dt_, dt_limit_, stable_fraction, t_c_min_));
    } else {
        if (t_c_min_ == 1e300)
            scene.fail(sim.line_time_step, "simulation.time_step",
                       "automatic time step needs a contact in the scene; set time_step");
        dt_ = t_c_min_ / sim.steps_per_contact;
        if (dt_ > dt_limit_ && !scene.allow_unstable)
            scene.fail(sim.line_time_step, "simulation.steps_per_contact",
                       fmt::format("{} steps per contact give dt = {:.4g} s above the stability limit {:.4g} s",
                                   sim.steps_per_contact, dt_, dt_limit_));
    }
}

template <int Dim>
void Solver<Dim>::set_inertia(int b, const typename S::Inertia& inertia) {
    auto& B = bodies_;
    const AngVel w = B.w[b];
    B.inertia[b] = inertia;
    B.update_inverse_inertia(b);
    if constexpr (Dim == 3) {
        const Eigen::Matrix3d r = B.q[b].toRotationMatrix();
        B.l[b] = r * inertia.asDiagonal() * r.transpose() * w;
    } else {
        B.l[b] = inertia * w;
    }
}

// Per-body pieces of the step, shared by step() and compute_forces() so both give the same bits.
namespace detail {
#ifdef RODEM_PASS_CYCLES
/// Measurement build only (cmake -DRODEM_PASS_CYCLES=ON, one thread): time-stamp counts of the
/// force blocks' three parts, printed at exit, for the cycles per pair and per candidate quoted
/// in bench/SOLVER_NOTES.md §11.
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
/// Called by both threads of a team of two: runs f(i) once for every i in [0, n), the first
/// thread from 0 up, the second from n - 1 down, until they meet, so that each keeps a
/// contiguous run and where they meet follows the work actually done (the two cores of this
/// VM do not run equally fast: the same static share took one thread 30 % longer than the
/// other). `taken` is shared and 0 at the start. No barrier. Returns false, doing nothing, in
/// a team of another size.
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

/// Velocities predicted at the force time, the speed of the body's end sphere centres for the
/// reject margin (returned), the bound on its surface speed, its angular speed (spin), and the
/// force reset to the body's own loads.
template <int Dim, class B_, class V_, class W_, class E_, class T_>
[[gnu::always_inline]] inline double prepare_force(B_& B, int b, double h, const typename Space<Dim>::Vec& gravity,
                                                   V_& v_pred, W_& w_pred, std::vector<double>& speed_bound,
                                                   std::vector<double>& spin_bound, double& spin,
                                                   const E_& ext_force, const T_& ext_torque) {
    using S = Space<Dim>;
    v_pred[b] = B.v[b] + (h * B.inv_mass[b]) * B.force[b];
    w_pred[b] = S::apply(B.inv_inertia_world[b], typename S::AngVel(B.l[b] + h * B.torque[b]));
    const double lever = 0.5 * B.shape[b].L();
    const double w_norm = std::sqrt(S::dot(w_pred[b], w_pred[b]));
    const double speed = v_pred[b].norm() + w_norm * lever;
    spin_bound[b] = w_norm * (lever + B.shape[b].r());
    speed_bound[b] = v_pred[b].norm() + spin_bound[b];
    spin = std::max(spin, w_norm);
    B.force[b] = B.mass[b] * gravity + ext_force[b];
    B.torque[b] = ext_torque[b];
    return speed;
}
}  // namespace detail

template <int Dim>
void Solver<Dim>::step() {
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    const long n_mobile = static_cast<long>(B.mobile.size());
    const bool parallel = parallel_sweeps();
    const bool stale = neighbors_.stale(B);
    // Kick, drift, rotate, and prepare the force pass: one sweep over the bodies, which also
    // finds the fastest body (reject margin) and the furthest moved beyond its half skin
    // (neighbour rebuild when positive).
    double over_skin = -std::numeric_limits<double>::infinity();
    double v_max = 0.0, spin = 0.0;
    auto sweep = [&](long m, double& vm, double& mv, double& sp) {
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
        vm = std::max(vm, detail::prepare_force<Dim>(B, b, h, gravity_, v_pred_, w_pred_, speed_bound_, spin_bound_,
                                                     sp, ext_force_, ext_torque_));
        if (!stale) mv = std::max(mv, neighbors_.excess(B, b));
    };
    t_ += dt_;  // (the sweep does not read the time; the force pass does)
    // The closing kick is given in the contact pass when it can; a non-finite or too fast body
    // raises the flag (the max), and then check_guards finds and names it.
    bool kicked = false;
    if (parallel && !stale && pass_parallel()) {
        // While the lists hold, one thread team for the whole step: the sweep, then the contact
        // pass with the closing kick, joined by barriers only. Each team start wakes the
        // sleeping threads, which costs tens of microseconds here: too much for short steps.
        bool rebuild = false;
        begin_pass(true);  // (depends on the lists only; redone after a rebuild)
#pragma omp parallel
        {
#pragma omp for schedule(static) reduction(max : v_max, over_skin, spin)
            for (long m = 0; m < n_mobile; ++m) sweep(m, v_max, over_skin, spin);
            // After the loop's barrier every thread reads the same reduced values.
            if (over_skin > 0.0) {
#pragma omp single nowait
                rebuild = true;
            } else {
                run_pass(v_max, spin);
            }
        }
        kicked = rebuild ? contact_forces(v_max, spin, true, true) : kicked_;
    } else {
        if (parallel) {
#pragma omp parallel for schedule(static) reduction(max : v_max, over_skin, spin)
            for (long m = 0; m < n_mobile; ++m) sweep(m, v_max, over_skin, spin);
        } else {
            for (long m = 0; m < n_mobile; ++m) sweep(m, v_max, over_skin, spin);
        }
        kicked = contact_forces(v_max, spin, stale || over_skin > 0.0, true);
    }
    const double bad =
        kicked ? kick_bad_ : detail::max_over(n_mobile, parallel, [&](long m) { return closing_kick(B.mobile[m]); });
    ++steps_;
    if (bad > 0.0 || max_overlap_ratio_ > overlap_limit) check_guards();
}

template <int Dim>
[[gnu::always_inline]] inline double Solver<Dim>::closing_kick(int b) {
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    B.v[b] += (h * B.inv_mass[b]) * B.force[b];
    B.l[b] += h * B.torque[b];
    B.w[b] = S::apply(B.inv_inertia_world[b], B.l[b]);
    const double v2 = B.v[b].squaredNorm();
    if (!std::isfinite(v2 + S::dot(B.l[b], B.l[b]) + B.x[b].squaredNorm())) return 2.0;
    return v2 > speed_limit * speed_limit ? 1.0 : 0.0;
}

template <int Dim>
void Solver<Dim>::compute_forces() {
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    const long n_mobile = static_cast<long>(B.mobile.size());
    double v_max = 0.0, spin = 0.0;
    for (long m = 0; m < n_mobile; ++m)  // (rare: at construction and set-up)
        v_max = std::max(v_max, detail::prepare_force<Dim>(B, B.mobile[m], h, gravity_, v_pred_, w_pred_, speed_bound_,
                                                           spin_bound_, spin, ext_force_, ext_torque_));
    contact_forces(v_max, spin, neighbors_.needs_rebuild(B));
}

template <int Dim>
void Solver<Dim>::update_neighbors() {
    auto& B = bodies_;
    // Neighbours close in memory: renumber the bodies in cell order now and then (large scenes).
    if (B.n_spheres() >= sort_threshold && neighbors_.n_builds % sort_every == 0) sort_bodies();
    if (periodic_.any)
        for (int b : B.mobile) {
            const Vec x0 = B.x[b];
            periodic_.wrap(B.x[b]);
            if (B.x[b] == x0) continue;
            if (B.shape[b].is_sphere())
                B.sphere_x[B.first_sphere[b]] = B.x[b];
            else
                B.update_spheres(b);
        }
    neighbors_.block_contacts = block_contacts;
    neighbors_.rod_search = rod_search;
    neighbors_.build(B, walls_, t_);
}

template <int Dim>
bool Solver<Dim>::contact_forces(double v_max, double spin_max, bool rebuild, bool kick) {
    if (rebuild) update_neighbors();
    begin_pass(kick);
    if (pass_parallel()) {
#pragma omp parallel
        run_pass(v_max, spin_max);
    } else {
        run_pass(v_max, spin_max);
    }
    return kicked_;
}

template <int Dim>
bool Solver<Dim>::pass_parallel() const {
#ifdef _OPENMP
    return neighbors_.n_blocks() > 1 && omp_get_max_threads() > 1;
#else
    return false;
#endif
}

template <int Dim>
void Solver<Dim>::begin_pass(bool kick) {
    // Every body must be in a block, and no contact may come after the blocks (the extras).
    const auto& bbf = neighbors_.block_body_first;
    kick_in_pass_ = kick && neighbors_.n_blocks() >= 1 && bbf.front() == 0 && bbf.back() == bodies_.n_bodies() &&
                    neighbors_.extra_pairs.empty() && neighbors_.extra_walls.empty();
    kicked_ = false;
    blocks_taken_ = 0;
    received_taken_ = 0;
    const int n_blocks = neighbors_.n_blocks();
    // The boundary slots start each pass at zero: the pass that reads a slot zeroes it (see
    // received), and new lists get new zeroed slots.
    if (neighbors_.n_builds != slots_builds_ || slots_.size() != neighbors_.slot_body.size()) {
        slots_.assign(neighbors_.slot_body.size(), Slot{Vec::Zero(), S::zero_angvel()});
        slots_builds_ = neighbors_.n_builds;
    }
    candidates_.resize(neighbors_.pairs.size());
    // Second springs of capsule pairs: the lists keep none when they were built (or loaded)
    // without a non-zero one; all zero then.
    if (has_capsules_ && neighbors_.pair_xi2.size() != neighbors_.pairs.size())
        neighbors_.pair_xi2.assign(neighbors_.pairs.size(), Vec::Zero());
    block_guard_.assign(n_blocks, Guard{});
    if (kick_in_pass_) block_bad_.assign(n_blocks, 0.0);
}

template <int Dim>
void Solver<Dim>::run_pass(double v_max, double spin_max) {
    std::visit(
        [&](const auto& table) {
            using Normal = typename std::decay_t<decltype(table)>::value_type;
            const bool contact = damping_mass_ == DampingMassKind::contact;
            auto pass = [&]<bool F, DampingMassKind DM>() {
                if (has_capsules_)
                    contact_pass<Normal, F, DM, true>(table, v_max, spin_max);
                else
                    contact_pass<Normal, F, DM, false>(table, v_max, spin_max);
            };
            if (frictional_) {
                if (contact) pass.template operator()<true, DampingMassKind::contact>();
                else pass.template operator()<true, DampingMassKind::body>();
            } else {
                if (contact) pass.template operator()<false, DampingMassKind::contact>();
                else pass.template operator()<false, DampingMassKind::body>();
            }
        },
        normal_);
}

template <int Dim>
template <class Normal, bool Frictional, DampingMassKind DM, bool Capsules>
void Solver<Dim>::contact_pass(const std::vector<Normal>& table, double v_max, double spin_max) {
    auto& B = bodies_;
    // A pair further apart than this cannot touch within the step's window.
    const double reject_margin = 2.0 * v_max * dt_;
    // Tighter, per pair: a contact's window [delta - dt/2 |delta_dot|, delta + ...] reaches a
    // positive overlap only if the gap g < dt/2 |v_rel| at the contact point, which lies within
    // L/2 + r + g/2 of each centre: g (1 - dt/4 (w_i + w_j)) < dt/2 (bound_i + bound_j), so
    // g < dt/2 (bound_i + bound_j) / (1 - dt/2 spin_max). A pair dropped so is exactly one whose
    // window the law finds empty (the slack covers rounding): the same bits, fewer contacts.
    // A pair that passes but does not overlap is tested again with the relative velocity of
    // the centres, |v_j - v_i| + |w_i| (L_i/2 + r_i) + |w_j| (...), in place of the sum of the
    // bounds (in a flowing bed most near pairs move together).
    const double rot = 0.5 * dt_ * spin_max;
    const double bound_scale = rot < 0.5 ? 0.5 * dt_ / (1.0 - rot) * (1.0 + 1e-9) : 1e150;
    const double* speed_bound = speed_bound_.data();
    const double* spin_bound = spin_bound_.data();
    const double dt = dt_;
    const int nm = n_materials_;
    auto& pairs = neighbors_.pairs;
    Vec* const pair_xi2 = neighbors_.pair_xi2.data();  // (sized when Capsules, see begin_pass)
    auto& walls = neighbors_.wall_contacts;
    const auto& shift = neighbors_.shift;
    const int n_blocks = neighbors_.n_blocks();
    const bool kick = kick_in_pass_;

    // The contact's force on the second body f (first -> second along n) is added to both
    // bodies: the first always (it is in the running block), the second directly when it is in
    // the same block, else into the pair's slot. bj = -1: a wall.
    auto apply = [&](int bi, int bj, const Vec& ra, const Vec& rb, const Vec& f, Slot* slot)
                     __attribute__((always_inline)) {
        if (!B.fixed[bi]) {
            B.force[bi] -= f;
            B.torque[bi] -= S::cross(ra, f);
        }
        if (bj < 0) return;
        if (slot) {
            slot->f += f;
            slot->tq += S::cross(rb, f);
        } else if (!B.fixed[bj]) {
            B.force[bj] += f;
            B.torque[bj] += S::cross(rb, f);
        }
    };

    // A block's running tally, and the law's coefficients of its last contact: consecutive
    // contacts mostly share the effective mass and R* (equal rods, or a rod and a wall), and
    // then the division and square roots they cost are not redone (same values, same bits).
    struct Tally : Guard {
        int pair = -1;
        double inv_m = 0.0, r_star = 0.0;
        typename Normal::Coeffs cf{};
        double ri = -1.0, rj = -1.0, r_star_ij = 0.0;
    };

    // Shared by sphere-sphere and sphere-wall: law, damping mass, tangential spring. xj_body is
    // the second body's centre in the image of the contact (unused for a wall).
    auto resolve = [&](int bi, int bj, const Vec& xj_body, const Vec& c, const Vec& n, double delta, double r_star,
                       double r_guard, int pair, Vec& xi, Slot* slot, Tally& g) __attribute__((always_inline)) {
        const Vec ra = c - B.x[bi];
        // Fixed bodies keep zero predicted velocities and inverse inertia: no branch needed.
        const Vec va = v_pred_[bi] + S::cross(w_pred_[bi], ra);
        Vec rb = Vec::Zero(), vb = Vec::Zero();
        if (bj >= 0) {
            rb = c - xj_body;
            vb = v_pred_[bj] + S::cross(w_pred_[bj], rb);
        }
        const Vec v_rel = vb - va;
        const double delta_dot = -v_rel.dot(n);
        double inv_m = B.inv_mass[bi] + (bj >= 0 ? B.inv_mass[bj] : 0.0);
        if constexpr (DM == DampingMassKind::contact) {
            inv_m += S::rotational_compliance(B.inv_inertia_world[bi], ra, n);
            if (bj >= 0) inv_m += S::rotational_compliance(B.inv_inertia_world[bj], rb, n);
        }
        if (delta > g.ratio * 2.0 * r_guard) g.ratio = delta / (2.0 * r_guard), g.body = bi;
        const Normal& law = table[pair];
        if (pair != g.pair || inv_m != g.inv_m || r_star != g.r_star)
            g.pair = pair, g.inv_m = inv_m, g.r_star = r_star, g.cf = law.coeffs(1.0 / inv_m, r_star);
        const NormalResult nr = law.force(delta, delta_dot, dt, g.cf);
        if (nr.active == 0.0) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
        ++g.active;
        Vec f = nr.force * n;
        if constexpr (Frictional) {
            const PairFriction& fr = friction_[pair];
            if (fr.mu > 0.0) {
                const Vec v_t = v_rel - v_rel.dot(n) * n;
                // The law's own stiffness and damping at this overlap (no second evaluation).
                const double k_t = fr.kt_ratio * nr.stiffness;
                const double gamma_t = fr.gt_ratio > 0.0 ? fr.gt_ratio * nr.damping * nr.damping_scale : 0.0;
                f += CundallStrack::force(xi, n, v_t, k_t, gamma_t, fr.mu, nr.force, dt, nr.active);
            }
        }
        apply(bi, bj, ra, rb, f, slot);
    };

    // One sphere-sphere (or capsule) contact between points xa (on sphere i) and xb (on j's
    // image nearest i).
    auto pair_contact = [&](const PairContact<Dim>& p, const Vec& xa, const Vec& xb, const Vec& sh, Vec& xi,
                            Slot* slot, Tally& g) __attribute__((always_inline)) {
        const Vec d = xb - xa;
        const double ri = B.sphere_r[p.i], rj = B.sphere_r[p.j];
        const double rs = ri + rj;
        const double reach = rs + reject_margin;
        const double dist2 = d.squaredNorm();
        if (dist2 >= reach * reach) {
            // Not touching: the spring is forgotten (written only when it holds something, so
            // idle pairs do not dirty their cache lines).
            if constexpr (Frictional)
                if (xi.squaredNorm() != 0.0) xi = Vec::Zero();
            return;
        }
        const double dist = std::sqrt(dist2);
        if (dist > rs) {
            const double rel = (v_pred_[p.bj] - v_pred_[p.bi]).norm() + spin_bound[p.bi] + spin_bound[p.bj];
            if (dist - rs >= rs * 1e-12 + bound_scale * rel) {
                if constexpr (Frictional) xi = Vec::Zero();
                return;
            }
        }
        const Vec n = d * (1.0 / dist);
        const double delta = rs - dist;
        const Vec c = xa + (ri - 0.5 * delta) * n;
        if (ri != g.ri || rj != g.rj) g.ri = ri, g.rj = rj, g.r_star_ij = ri * rj / rs;
        const double r_star = g.r_star_ij;
        resolve(p.bi, p.bj, Vec(B.x[p.bj] + sh), c, n, delta, r_star, std::min(ri, rj),
                B.material[p.bi] * nm + B.material[p.bj], xi, slot, g);
    };
    auto wall_contact = [&](const Wall<Dim>& w, int sphere, const Vec& x, Vec& xi, Tally& g)
                            __attribute__((always_inline)) {
        Vec n;
        const double r = B.sphere_r[sphere];
        const double delta = w.overlap(x, r, n);
        const int b = B.sphere_body[sphere];
        // (The walls stand still: the body's own bound is the relative speed's, as for a pair.)
        if (delta <= -reject_margin || -delta >= r * 1e-12 + bound_scale * speed_bound[b] ||
            (w.has_seam && w.defers(x, walls_, t_))) {
            if constexpr (Frictional) xi = Vec::Zero();
            return;
        }
        const Vec c = x - (r - 0.5 * delta) * n;
        // The sphere's body is the first body and the wall (-1) the second, so the normal passed
        // points from the sphere into the wall.
        resolve(b, -1, Vec::Zero(), c, Vec(-n), delta, r, r, B.material[b] * nm + w.material, xi, nullptr, g);
    };

    auto one_pair_at = [&](PairContact<Dim>& p, Vec* xi2, Tally& g) __attribute__((always_inline)) {
        Slot* const slot = p.slot >= 0 ? &slots_[p.slot] : nullptr;  // (zero at the start of the pass)
        const Vec& sh = shift[p.image];
        if constexpr (Capsules) {
            const double ha = B.sphere_half_length[p.i], hb = B.sphere_half_length[p.j];
            if (ha > 0.0 || hb > 0.0) {
                const Vec ua = (2.0 * ha) * B.a[p.bi], ub = (2.0 * hb) * B.a[p.bj];
                const Vec xj = B.sphere_x[p.j] + sh;
                Vec ca[2], cb[2];
                const int mc =
                    geometry::segment_contacts(Vec(B.sphere_x[p.i] - 0.5 * ua), ua, Vec(xj - 0.5 * ub), ub, ca, cb);
                pair_contact(p, ca[0], cb[0], sh, p.xi, slot, g);
                if (mc == 2)
                    pair_contact(p, ca[1], cb[1], sh, *xi2, slot, g);
                else if constexpr (Frictional)
                    *xi2 = Vec::Zero();
                return;
            }
        }
        pair_contact(p, B.sphere_x[p.i], Vec(B.sphere_x[p.j] + sh), sh, p.xi, slot, g);
    };
    auto one_pair = [&](long m, Tally& g) __attribute__((always_inline)) {
        one_pair_at(pairs[m], Capsules ? pair_xi2 + m : nullptr, g);
    };
    auto one_wall_at = [&](WallContact<Dim>& wc, Tally& g) __attribute__((always_inline)) {
        const Wall<Dim>& w = walls_[wc.wall];
        if (!w.active(t_)) return;
        if constexpr (Capsules) {
            const double h = B.sphere_half_length[wc.sphere];
            if (h > 0.0) {
                const int b = B.sphere_body[wc.sphere];
                Vec c[2];
                const int mc = w.core_points(Vec(B.sphere_x[wc.sphere] - h * B.a[b]), Vec((2.0 * h) * B.a[b]), c);
                wall_contact(w, wc.sphere, c[0], wc.xi, g);
                if (mc == 2)
                    wall_contact(w, wc.sphere, c[1], wc.xi2, g);
                else if constexpr (Frictional)
                    wc.xi2 = Vec::Zero();
                return;
            }
        }
        wall_contact(w, wc.sphere, B.sphere_x[wc.sphere], wc.xi, g);
    };
    auto one_wall = [&](long m, Tally& g) __attribute__((always_inline)) { one_wall_at(walls[m], g); };

    const auto& bp = neighbors_.block_pair_first;
    const auto& bw = neighbors_.block_wall_first;
    const auto& bs = neighbors_.block_slot_first;
    const auto& slot_body = neighbors_.slot_body;
    // Most listed pairs do not touch: a tight first sweep (no unpredictable branch) keeps the
    // candidates, in pair order, and the contact sweep visits only those. Boundary slots of
    // pairs left out are zeroed here.
    auto own = [&](int k) {
        // A local tally, stored once: neighbouring blocks' guards share cache lines, and two
        // threads bumping them on every contact would bounce the line between the cores.
        Tally g;
        int* cand = candidates_.data() + bp[k];
        long nc = 0;
#ifdef RODEM_PASS_CYCLES
        const auto c0 = __builtin_ia32_rdtsc();
#endif
        for (long m = bp[k]; m < bp[k + 1]; ++m) {
            auto& p = pairs[m];
            const Vec d = B.sphere_x[p.j] + shift[p.image] - B.sphere_x[p.i];
            const double rs = B.sphere_r[p.i] + B.sphere_r[p.j];
            double reach = std::min(rs + reject_margin,
                                    rs * (1.0 + 1e-12) + bound_scale * (speed_bound[p.bi] + speed_bound[p.bj]));
            double cores = 0.0;
            if constexpr (Capsules) {
                cores = B.sphere_half_length[p.i] + B.sphere_half_length[p.j];
                reach += cores;
            }
            const bool near = d.squaredNorm() < reach * reach;
            cand[nc] = static_cast<int>(m);
            nc += near;
            // A spring left by a contact that ended is forgotten. One branch, rarely taken (most
            // pairs are neither near nor hold a spring): branching on `near` itself was
            // mispredicted for about every tenth pair.
            if constexpr (Frictional) {
                if (static_cast<int>(!near) & static_cast<int>(p.xi.squaredNorm() != 0.0)) p.xi = Vec::Zero();
                if constexpr (Capsules)
                    if (!near && cores > 0.0 && pair_xi2[m].squaredNorm() != 0.0) pair_xi2[m] = Vec::Zero();
            }
        }
#ifdef RODEM_PASS_CYCLES
        const auto c1 = __builtin_ia32_rdtsc();
#endif
        for (long c = 0; c < nc; ++c) one_pair(cand[c], g);
#ifdef RODEM_PASS_CYCLES
        const auto c2 = __builtin_ia32_rdtsc();
#endif
        for (long m = bw[k]; m < bw[k + 1]; ++m) one_wall(m, g);
#ifdef RODEM_PASS_CYCLES
        detail::pass_cycles.add(c1 - c0, c2 - c1, __builtin_ia32_rdtsc() - c2, bp[k + 1] - bp[k], nc);
#endif
        block_guard_[k] = g;
    };
    auto received = [&](int k) {
        // Each slot is zeroed once read, by the thread that reads it: ready for the next pass
        // (zeroed by another thread, e.g. before the pass, its cache line would cross between
        // the cores once more per step; zeroed in the candidate sweep, a branch per pair).
        for (int e = bs[k]; e < bs[k + 1]; ++e) {
            const int b = slot_body[e];
            if (!B.fixed[b]) {
                B.force[b] += slots_[e].f;
                B.torque[b] += slots_[e].tq;
            }
            slots_[e] = {Vec::Zero(), S::zero_angvel()};
        }
        if (kick) {  // the block's bodies now have all their forces
            const auto& bbf = neighbors_.block_body_first;
            double bad = 0.0;
            for (int b = bbf[k]; b < bbf[k + 1]; ++b)
                if (!B.fixed[b]) bad = std::max(bad, closing_kick(b));
            block_bad_[k] = bad;
        }
    };
    // Run by every thread of a team (the worksharing loops share the blocks out) or by one
    // thread alone (they run whole): each block's sums are the same whichever thread runs it.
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
#pragma omp single nowait
    {
    // Contacts of bodies added since the last build, after the blocks, on one thread.
    Tally extra;
    for (std::size_t e = 0; e < neighbors_.extra_pairs.size(); ++e)
        one_pair_at(neighbors_.extra_pairs[e], &neighbors_.extra_xi2[e], extra);
    for (auto& wc : neighbors_.extra_walls) one_wall_at(wc, extra);
    Guard total;
    for (const Guard& g : block_guard_) {  // block order: independent of the threads
        total.active += g.active;
        if (g.ratio > total.ratio) total.ratio = g.ratio, total.body = g.body;
    }
    total.active += extra.active;
    if (extra.ratio > total.ratio) total.ratio = extra.ratio, total.body = extra.body;
    n_active_ = total.active;
    max_overlap_ratio_ = total.ratio;
    max_overlap_body_ = total.body;
    if (kick) {
        kick_bad_ = 0.0;
        for (double b : block_bad_) kick_bad_ = std::max(kick_bad_, b);
        kicked_ = true;
    }
    }  // single (the end of the team's region is the barrier after it)
}

template <int Dim>
std::string Solver<Dim>::save_state() const {
    ByteWriter w;
    const auto& B = bodies_;
    w.bytes = "RODEMST4";
    w.put(Dim);
    w.put(t_), w.put(dt_), w.put(steps_), w.put(next_id_), w.put(gravity_);
    w.put(B.id), w.put(B.x), w.put(B.v), w.put(B.q), w.put(B.l), w.put(B.w), w.put(B.force), w.put(B.torque);
    w.put(B.mass), w.put(B.inv_mass), w.put(B.inertia), w.put(B.inv_inertia_world);
    w.put(static_cast<std::uint64_t>(B.shape.size()));  // field by field: RodShape has padding
    for (const auto& s : B.shape) w.put(s.N), w.put(s.d), w.put(s.s), w.put(s.L_core);
    w.put(B.material), w.put(B.fixed), w.put(B.first_sphere), w.put(B.mobile), w.put(B.a);
    w.put(B.sphere_x), w.put(B.sphere_r), w.put(B.sphere_offset), w.put(B.sphere_half_length), w.put(B.sphere_body);
    w.put(has_capsules_);
    w.put(v_pred_), w.put(w_pred_), w.put(ext_force_), w.put(ext_torque_);
    neighbors_.save(w);
    return w.bytes;
}

template <int Dim>
void Solver<Dim>::load_state(std::string_view bytes) {
    // Format 3 adds the lists of bodies added since the last build, format 4 the per-body half
    // skins; formats 2 and 3 are still read (their skins were all skin / 2).
    slots_builds_ = -1;  // (the slots belong to the lists being replaced)
    const std::string_view magic = bytes.substr(0, 8);
    const bool v4 = magic == "RODEMST4", v3 = v4 || magic == "RODEMST3";
    if (!v3 && magic != "RODEMST2") throw std::runtime_error("not a rodem state (bad magic)");
    ByteReader r{bytes, 8};
    int dim = 0;
    r.get(dim);
    if (dim != Dim) throw std::runtime_error(fmt::format("state is {}D, scene is {}D", dim, Dim));
    auto& B = bodies_;
    r.get(t_), r.get(dt_), r.get(steps_), r.get(next_id_), r.get(gravity_);
    r.get(B.id), r.get(B.x), r.get(B.v), r.get(B.q), r.get(B.l), r.get(B.w), r.get(B.force), r.get(B.torque);
    r.get(B.mass), r.get(B.inv_mass), r.get(B.inertia), r.get(B.inv_inertia_world);
    std::uint64_t n_shapes = 0;
    r.get(n_shapes);
    r.need(n_shapes * (sizeof(int) + 3 * sizeof(double)));
    B.shape.resize(n_shapes);
    for (auto& s : B.shape) r.get(s.N), r.get(s.d), r.get(s.s), r.get(s.L_core);
    r.get(B.material), r.get(B.fixed), r.get(B.first_sphere), r.get(B.mobile), r.get(B.a);
    r.get(B.sphere_x), r.get(B.sphere_r), r.get(B.sphere_offset), r.get(B.sphere_half_length), r.get(B.sphere_body);
    r.get(has_capsules_);
    r.get(v_pred_), r.get(w_pred_), r.get(ext_force_), r.get(ext_torque_);
    speed_bound_.assign(B.x.size(), 0.0);  // (set by every force pass for a mobile body)
    spin_bound_.assign(B.x.size(), 0.0);
    neighbors_.load(r, v3, v4);
    if (r.pos != bytes.size()) throw std::runtime_error("state has trailing bytes");
    for (int m : B.material)
        if (m < 0 || m >= n_materials_) throw std::runtime_error("state refers to a material the scene lacks");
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
