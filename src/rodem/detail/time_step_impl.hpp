// SPDX-License-Identifier: MIT
// Solver<Dim>'s time step: the shortest contact the scene's bodies can make, single or compound
// (docs/model.md, Time step), and the stability limit. Included by solver_impl.hpp only.
#pragma once
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "rodem/solver.hpp"

namespace rodem {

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
                    const double single = law.contact_time(m_contact, v_est, 0.5 * r_min);
                    const double compound =
                        m_compound < 1e300 ? law.contact_time(m_compound, v_est, 0.5 * r_min) : 1e300;
                    if (!(single > 0.0 && compound > 0.0 && std::isfinite(single) && std::isfinite(compound)))
                        scene.fail(scene.materials[a].line, fmt::format("material[{}]", a),
                                   fmt::format("its contact with material[{}] lasts {:.4g} s: the density, stiffness "
                                               "and sizes are beyond double precision",
                                               c, std::abs(std::isfinite(single) && single > 0.0 ? compound : single)));
                    t_c_single_ = std::min(t_c_single_, single);
                    t_c_compound_ = std::min(t_c_compound_, compound);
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

}  // namespace rodem
