// SPDX-License-Identifier: MIT
// Solver<Dim>'s periodic box: its axes, Lees-Edwards shear, the bodies' wrap into it, and the
// pressure control that scales it (docs/shear.md). Included by solver_impl.hpp only.
#pragma once
#include <algorithm>
#include <cmath>

#include "rodem/solver.hpp"
#include "rodem/stress.hpp"

namespace rodem {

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
void Solver<Dim>::set_shear(double shear_rate, double offset) {
    periodic_.shear = true;
    periodic_.shear_rate = shear_rate;
    periodic_.offset = std::remainder(offset, periodic_.length(Periodic<Dim>::flow));
    neighbors_.shear_margin = neighbors_.skin;
    neighbors_.set_periodic(periodic_);
}

template <int Dim>
void Solver<Dim>::start_on_profile(int b) {
    if (bodies_.fixed[b]) return;
    constexpr int f = Periodic<Dim>::flow, g = Periodic<Dim>::gradient;
    const double u = periodic_.profile(bodies_.x[b][g]);
    bodies_.v[b][f] += u;
    v_pred_[b][f] += u;
    v_step_[b][f] += u;
}

template <int Dim>
void Solver<Dim>::set_pressure_control(double target, double time, bool each_axis) {
    target_pressure_ = target;
    pressure_time_ = time;
    pressure_each_axis_ = each_axis;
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
            v_step_[b][Periodic<Dim>::flow] += dv;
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
    const BoxStress<Dim> st = box_stress(*this);
    const double p = st.pressure;
    const double span = dt_ * static_cast<double>(pressure_every);
    auto strain = [&](double p_now) {
        return std::clamp((p_now - target_pressure_) / (target_pressure_ * pressure_time_) * span, -1e-3, 1e-3);
    };
    if (!periodic_.shear) {
        // Every axis periodic: each length scaled by the mean pressure's strain (isotropic) or by
        // its own normal stress's, the bodies' centres affinely about the lower corner.
        const auto sig = st.total();
        for (int a = 0; a < Dim; ++a) {
            const double l0 = periodic_.length(a);
            const double l = std::max(l0 * (1.0 + strain(pressure_each_axis_ ? sig(a, a) : p)), min_height_);
            const double lo = periodic_.lo[a], k = l / l0;
            periodic_.hi[a] = lo + l;
            for (int b : bodies_.mobile) bodies_.x[b][a] = lo + (bodies_.x[b][a] - lo) * k;
        }
        neighbors_.set_box(periodic_);  // (the image shifts follow the lengths)
        return;
    }
    double e = strain(p);
    constexpr int g = Periodic<Dim>::gradient;
    const double lo = periodic_.lo[g];
    const double l = std::max(periodic_.length(g) * (1.0 + e), min_height_);  // (the pressure is then not reached)
    e = l / periodic_.length(g) - 1.0;
    periodic_.hi[g] = lo + l;
    // The bodies' heights follow affinely; their spheres follow in the next step's drift.
    for (int b : bodies_.mobile) bodies_.x[b][g] = lo + (bodies_.x[b][g] - lo) * (1.0 + e);
}

}  // namespace rodem
