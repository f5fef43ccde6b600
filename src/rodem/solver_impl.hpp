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
#include "rodem/stress.hpp"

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
        w.kind = ws.type;
        if (ws.type == WallKind::plane) {
            w.point = detail::to_vec<Dim>(ws.point);
            w.normal = detail::to_vec<Dim>(ws.normal).normalized();
        } else {
            for (const auto& v : ws.vertices) w.vertices.push_back(detail::to_vec<Dim>(v));
            w.point = w.vertices[0];
            w.normal = S::wall_normal(w.vertices);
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
    if (sim.any_periodic()) {
        std::array<bool, Dim> axes{};
        for (int a = 0; a < Dim; ++a) axes[a] = sim.periodic[a];
        periodic_.axis = axes;
        periodic_.lo = detail::to_vec<Dim>(sim.box_min);
        periodic_.hi = detail::to_vec<Dim>(sim.box_max);
        periodic_.any = true;
        wrap_bodies();
        neighbors_.set_periodic(periodic_);
        if (sim.shear) set_shear(sim.shear_rate);
        if (sim.pressure > 0.0) {
            // Default time of the control: 20 inertial times d sqrt(rho / p) of the thinnest rod.
            const double rho = mats.front().density;
            set_pressure_control(sim.pressure, sim.pressure_time > 0.0 ? sim.pressure_time
                                                                       : 20.0 * d_min * std::sqrt(rho / sim.pressure));
        }
    }
    virial_every = scene.output.stress_every;
    compute_forces();
}

template <int Dim>
void Solver<Dim>::set_shear(double shear_rate) {
    periodic_.shear = true;
    periodic_.shear_rate = shear_rate;
    constexpr int f = Periodic<Dim>::flow, g = Periodic<Dim>::gradient;
    for (int b : bodies_.mobile) {
        const double u = periodic_.profile(bodies_.x[b][g]);
        bodies_.v[b][f] += u;
        v_pred_[b][f] += u;
    }
    neighbors_.shear_margin = neighbors_.skin;
    neighbors_.set_periodic(periodic_);
}

template <int Dim>
void Solver<Dim>::set_pressure_control(double target, double time) {
    target_pressure_ = target;
    pressure_time_ = time;
    // The lowest box the images stay meaningful in (as the scene's check): 2 x (the longest
    // body + skin), and 3 neighbour cells of 2 bounds + skin.
    const auto& B = bodies_;
    double longest = 0.0, bound = 0.0;
    for (int k = 0; k < B.n_spheres(); ++k) {
        const double b = B.sphere_r[k] + B.sphere_half_length[k];
        longest = std::max(longest, 2.0 * (std::abs(B.sphere_offset[k]) + b));
        bound = std::max(bound, b);
    }
    min_height_ = std::max(2.0 * (longest + neighbors_.skin), 3.0 * (2.0 * bound + neighbors_.skin)) * (1.0 + 1e-9);
}

template <int Dim>
void Solver<Dim>::wrap_bodies() {
    auto& B = bodies_;
    for (int b : B.mobile) {
        const Vec x0 = B.x[b];
        const double dv = periodic_.wrap_body(B.x[b], B.v[b], unwrap_[b]);
        if (B.x[b] == x0) continue;
        if (dv != 0.0) {  // (the force pass about to run uses the predicted velocity)
            v_pred_[b][Periodic<Dim>::flow] += dv;
            speed_bound_[b] += std::abs(dv);
        }
        if (B.shape[b].is_sphere())
            B.sphere_x[B.first_sphere[b]] = B.x[b];
        else
            B.update_spheres(b);
    }
}

template <int Dim>
void Solver<Dim>::advance_box() {
    if (!periodic_.shear) return;
    periodic_.offset += periodic_.image_speed() * dt_;
    neighbors_.set_box(periodic_);
    if (neighbors_.offset_expired()) neighbors_.invalidate();
}

template <int Dim>
void Solver<Dim>::control_pressure() {
    // Berendsen: strain rate (p - target) / (target time) over the pressure_every steps since the
    // last correction, at most 1e-3 at once.
    const double p = box_stress(*this).pressure;
    const double span = dt_ * static_cast<double>(pressure_every);
    double e = std::clamp((p - target_pressure_) / (target_pressure_ * pressure_time_) * span, -1e-3, 1e-3);
    constexpr int g = Periodic<Dim>::gradient;
    const double lo = periodic_.lo[g];
    const double l = std::max(periodic_.length(g) * (1.0 + e), min_height_);  // (the pressure is then not reached)
    e = l / periodic_.length(g) - 1.0;
    periodic_.hi[g] = lo + l;
    // The bodies' heights follow affinely; their spheres follow in the next step's drift.
    for (int b : bodies_.mobile) bodies_.x[b][g] = lo + (bodies_.x[b][g] - lo) * (1.0 + e);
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
    speed_bound_.push_back(0.0);  // (set by every force pass for a mobile body)
    spin_bound_.push_back(0.0);
    ext_force_.push_back(Vec::Zero());
    ext_torque_.push_back(S::zero_angvel());
    unwrap_.push_back(Vec::Zero());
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
    contacts_.clear();  // (they name bodies and spheres by the old indices)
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
bool Solver<Dim>::overlaps_anything(const Vec& x, const Vec& a, double h, double r, double gap) {
    if (neighbors_.any_within(bodies_, x, a, h, r + gap)) return true;
    for (const auto& w : walls_) {
        if (!w.active(t_)) continue;
        Vec n;
        if (h == 0.0) {
            if (w.overlap(x, r, n) > -gap) return true;
            continue;
        }
        Vec c[2];  // the core's points that touch the wall first (as the force pass finds them)
        const int m = w.core_points(Vec(x - h * a), Vec(2.0 * h * a), c);
        for (int k = 0; k < m; ++k)
            if (w.overlap(c[k], r, n) > -gap) return true;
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
        const double i_perp = S::inertia_perp(B.inertia[b]);
        const double lever = 0.5 * B.shape[b].L();
        m_contact = std::min(m_contact, 1.0 / (1.0 / B.mass[b] + lever * lever / i_perp));
    }
    if (n_mobile >= 2) {
        m_contact *= 0.5;
        for (int b : B.mobile) partner[B.material[b]] = 1;
    }
    t_c_single_ = t_c_compound_ = 1e300;
    double stable_fraction = 1.0;
    std::visit(
        [&](const auto& table) {
            using Law = typename std::decay_t<decltype(table)>::value_type;
            stable_fraction = Law::stable_fraction;
            const double m_compound = compound_contact_mass(table.front(), 0.5 * r_min);
            for (int a = 0; a < n_materials_; ++a)
                for (int c = 0; c < n_materials_; ++c) {
                    if (!used[a] || !partner[c]) continue;
                    const auto& law = table[a * n_materials_ + c];
                    t_c_single_ = std::min(t_c_single_, law.contact_time(m_contact, v_est, 0.5 * r_min));
                    if (m_compound < 1e300)
                        t_c_compound_ = std::min(t_c_compound_, law.contact_time(m_compound, v_est, 0.5 * r_min));
                }
        },
        normal_);
    t_c_min_ = std::min(t_c_single_, t_c_compound_);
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
            scene.fail(sim.line_steps_per_contact, "simulation.steps_per_contact",
                       fmt::format("{} steps per contact give dt = {:.4g} s above the stability limit {:.4g} s",
                                   sim.steps_per_contact, dt_, dt_limit_));
    }
}

template <int Dim>
template <class Law>
double Solver<Dim>::compound_contact_mass(const Law& law, double r_star) const {
    // The bodies' distinct kinds (shape, mass, fixed): scenes hold few.
    struct Kind {
        RodShape shape;
        double mass;
        bool fixed;
        int count;
    };
    const auto& B = bodies_;
    std::vector<Kind> kinds;
    for (int b = 0; b < B.n_bodies(); ++b) {
        const RodShape& sh = B.shape[b];
        auto same = [&](const Kind& k) {
            return k.shape.N == sh.N && k.shape.d == sh.d && k.shape.s == sh.s && k.shape.L_core == sh.L_core &&
                   k.mass == B.mass[b] && k.fixed == static_cast<bool>(B.fixed[b]);
        };
        auto it = std::find_if(kinds.begin(), kinds.end(), same);
        if (it == kinds.end())
            kinds.push_back({sh, B.mass[b], static_cast<bool>(B.fixed[b]), 1});
        else
            ++it->count;
    }
    // A compound of n contacts of stiffness k on the effective mass M_c lasts as one contact of
    // mass M_c / n (linear and Hertz alike: the law's stiffness scales by n).
    double m_min = 1e300;
    for (const Kind& a : kinds) {
        if (a.fixed) continue;
        if (!walls_.empty()) m_min = std::min(m_min, a.mass / flat_on_wall_contacts(a.shape));
        for (const Kind& b : kinds) {
            if (&a == &b && a.count < 2) continue;  // (a lone body does not meet itself)
            const double delta_ref = 0.01 * std::min(a.shape.d, b.shape.d);
            const double k_ref = law.stiffness(delta_ref, r_star);
            const double n = parallel_contacts(a.shape, b.shape, delta_ref,
                                               [&](double delta) { return law.stiffness(delta, r_star) / k_ref; });
            const double m_c = b.fixed ? a.mass : 1.0 / (1.0 / a.mass + 1.0 / b.mass);
            m_min = std::min(m_min, m_c / n);
        }
    }
    return m_min;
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
    const TeamGovernor::Step team_of_step(team);
    auto& B = bodies_;
    const double h = 0.5 * dt_;
    const long n_mobile = static_cast<long>(B.mobile.size());
    const bool parallel = parallel_sweeps();
    advance_box();
    const bool control = target_pressure_ > 0.0 && (steps_ + 1) % pressure_every == 0;
    virial_on_ = control || (virial_every > 0 && (steps_ + 1) % virial_every == 0);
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
    if (control) control_pressure();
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
    // A body gone non-finite (an unstable run) cannot be binned: name it before the grid is built.
    for (int k = 0; k < B.n_spheres(); ++k)
        if (!B.sphere_x[k].allFinite())
            throw SimulationError(fmt::format("body {} at t = {:.9g} s (step {}): non-finite position",
                                              B.id[B.sphere_body[k]], t_, steps_));
    // Neighbours close in memory: renumber the bodies in cell order now and then (large scenes).
    if (B.n_spheres() >= sort_threshold && neighbors_.n_builds % sort_every == 0) sort_bodies();
    if (periodic_.any) {
        periodic_.reduce_offset();  // (the lists about to be built fix the images' meaning)
        neighbors_.set_box(periodic_);
        wrap_bodies();
    }
    neighbors_.block_contacts = block_contacts;
    neighbors_.rod_search = rod_search;
    neighbors_.build(B, walls_, t_);
}

template <int Dim>
bool Solver<Dim>::contact_forces(double v_max, double spin_max, bool rebuild, bool kick) {
    if (rebuild) {
        update_neighbors();
        v_max += periodic_.image_speed();  // (a body wrapped across the sheared faces changed speed)
    }
    begin_pass(kick);
    if (pass_parallel()) {
#pragma omp parallel
        run_pass(v_max, spin_max);
    } else {
        run_pass(v_max, spin_max);
    }
    return kicked_;
}

namespace detail {
// RodShape has padding: its fields go one by one, so that equal states give equal bytes.
inline void put_field(ByteWriter& w, const std::vector<RodShape>& shapes) {
    w.put(static_cast<std::uint64_t>(shapes.size()));
    for (const auto& s : shapes) w.put(s.N), w.put(s.d), w.put(s.s), w.put(s.L_core);
}
inline void get_field(ByteReader& r, std::vector<RodShape>& shapes) {
    constexpr std::size_t bytes = sizeof(int) + 3 * sizeof(double);
    std::uint64_t n = 0;
    r.get(n);
    if (n > (r.bytes.size() - r.pos) / bytes) throw std::runtime_error("checkpoint is truncated or corrupt");
    shapes.resize(n);
    for (auto& s : shapes) r.get(s.N), r.get(s.d), r.get(s.s), r.get(s.L_core);
}
}  // namespace detail

template <int Dim>
std::string Solver<Dim>::save_state() const {
    // The layout is read back by load_state and checked field by field by src/io/checkpoint.cpp.
    ByteWriter w;
    const auto& B = bodies_;
    w.bytes = "RODEMST5";
    w.put(Dim);
    w.put(t_), w.put(dt_), w.put(steps_), w.put(next_id_), w.put(gravity_);
    w.put(B.id), w.put(B.x), w.put(B.v), w.put(B.q), w.put(B.l), w.put(B.w), w.put(B.force), w.put(B.torque);
    w.put(B.mass), w.put(B.inv_mass), w.put(B.inertia), w.put(B.inv_inertia_world);
    detail::put_field(w, B.shape);
    w.put(B.material), w.put(B.fixed), w.put(B.first_sphere), w.put(B.mobile), w.put(B.a);
    Bodies<Dim>::each_sphere_field(B, [&](const auto& field) { w.put(field); });
    w.put(has_capsules_);
    w.put(v_pred_), w.put(w_pred_), w.put(ext_force_), w.put(ext_torque_);
    // The box: its bounds (a pressure control moves them), the Lees-Edwards offset now and at
    // the last build, and the bodies' unwrap shifts.
    w.put(periodic_.lo), w.put(periodic_.hi), w.put(periodic_.offset), w.put(periodic_.turns), w.put(neighbors_.built_offset);
    w.put(neighbors_.built_height), w.put(unwrap_);
    neighbors_.save(w);
    return w.bytes;
}

template <int Dim>
void Solver<Dim>::load_state(std::string_view bytes) {
    slots_builds_ = -1;  // (the slots belong to the lists being replaced)
    contacts_.clear();
    const std::string_view magic = bytes.substr(0, 8);
    if (magic.substr(0, 7) == "RODEMST" && magic != "RODEMST5")
        throw std::runtime_error("a rodem state of an older format: rerun from the start");
    if (magic != "RODEMST5") throw std::runtime_error("not a rodem state (bad magic)");
    ByteReader r{bytes, 8};
    int dim = 0;
    r.get(dim);
    if (dim != Dim) throw std::runtime_error(fmt::format("state is {}D, scene is {}D", dim, Dim));
    auto& B = bodies_;
    r.get(t_), r.get(dt_), r.get(steps_), r.get(next_id_), r.get(gravity_);
    r.get(B.id), r.get(B.x), r.get(B.v), r.get(B.q), r.get(B.l), r.get(B.w), r.get(B.force), r.get(B.torque);
    r.get(B.mass), r.get(B.inv_mass), r.get(B.inertia), r.get(B.inv_inertia_world);
    detail::get_field(r, B.shape);
    r.get(B.material), r.get(B.fixed), r.get(B.first_sphere), r.get(B.mobile), r.get(B.a);
    Bodies<Dim>::each_sphere_field(B, [&](auto& field) { r.get(field); });
    r.get(has_capsules_);
    r.get(v_pred_), r.get(w_pred_), r.get(ext_force_), r.get(ext_torque_);
    Vec lo = Vec::Zero(), hi = Vec::Zero();
    double offset = 0.0, turns = 0.0;
    r.get(lo), r.get(hi), r.get(offset), r.get(turns), r.get(neighbors_.built_offset), r.get(neighbors_.built_height), r.get(unwrap_);
    if (periodic_.any) {
        // The axes and the fixed bounds are the scene's; a pressure control moves the top.
        constexpr int g = Periodic<Dim>::gradient;
        for (int a = 0; a < Dim; ++a)
            if (lo[a] != periodic_.lo[a] || (hi[a] != periodic_.hi[a] && !(target_pressure_ > 0.0 && a == g)) ||
                !(hi[a] > lo[a]))
                throw std::runtime_error("state has another periodic box than the scene");
        if (!std::isfinite(offset) || !std::isfinite(turns)) throw std::runtime_error("state has a bad shear offset");
        periodic_.hi = hi, periodic_.offset = offset, periodic_.turns = turns;
        neighbors_.set_box(periodic_);
    }
    speed_bound_.assign(B.x.size(), 0.0);  // (set by every force pass for a mobile body)
    spin_bound_.assign(B.x.size(), 0.0);
    bool sizes = B.consistent();
    each_solver_body_field([&](const auto& field) { sizes = sizes && field.size() == B.x.size(); });
    if (!sizes) throw std::runtime_error("state has inconsistent bodies");
    for (int m : B.material)
        if (m < 0 || m >= n_materials_) throw std::runtime_error("state refers to a material the scene lacks");
    neighbors_.load(r);
    if (r.pos != bytes.size()) throw std::runtime_error("state has trailing bytes");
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

#include "rodem/force_pass_impl.hpp"
