// SPDX-License-Identifier: MIT
// Solver<Dim>'s force pass: the grids of its exact sums, its set-up (ForcePass::begin), the law,
// friction, damping-mass policy and geometry chosen once, then the contact loop
// (contact_sweep.hpp). Included by solver_impl.hpp only.
#pragma once
#include <cmath>

#include "rodem/contact/damping_mass.hpp"
#include "rodem/detail/contact_sweep.hpp"
#include "rodem/force_pass.hpp"

namespace rodem {

template <int Dim>
void Solver<Dim>::set_sum_grids() {
    // The force scale: a contact of the lightest mobile body at its full stiffness over a
    // diameter, ~ m d / t_c^2 (1 N when the scene has none). The fine step lies 2^-72 below it:
    // 2^-52 of a contact pushing with a millionth of a diameter's overlap.
    double m_min = 1e300, d_min = 1e300;
    for (int b = 0; b < bodies_.n_bodies(); ++b) {
        d_min = std::min(d_min, bodies_.shape[b].d);
        if (!bodies_.fixed[b]) m_min = std::min(m_min, bodies_.mass[b]);
    }
    double scale = m_min * d_min / (t_c_min_ * t_c_min_);
    if (!(scale > 1e-200 && scale < 1e200)) scale = 1.0;
    if (!(d_min > 1e-200 && d_min < 1e200)) d_min = 1.0;
    force_grid_ = SumGrid::with_fine_step(std::ldexp(scale, -72));
    torque_grid_ = force_grid_.times(d_min);
}

template <int Dim>
bool Solver<Dim>::parallel_sweeps() const {
    const auto& B = bodies_;
    const bool big = static_cast<long>(B.mobile.size()) > parallel_threshold || B.n_spheres() > parallel_threshold;
    return big && detail::max_threads() > 1;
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
    pass_.begin(neighbors_, bodies_.n_bodies(), kick, virial_on_, record_contacts, has_capsules_);
}

template <int Dim>
PassInputs<Dim> Solver<Dim>::pass_inputs() {
    return {.bodies = bodies_,
            .lists = neighbors_,
            .pass = pass_,
            .walls = walls_,
            .friction = friction_.data(),
            .n_materials = n_materials_,
            .v_pred = v_pred_.data(),
            .w_pred = w_pred_.data(),
            .v_step = v_step_.data(),
            .w_step = w_step_.data(),
            .stretch = !setting_up_,
            .speed_bound = speed_bound_.data(),
            .spin_bound = spin_bound_.data(),
            .dt = dt_,
            .t = t_,
            .force_grid = force_grid_,
            .torque_grid = torque_grid_,
            .sheared = periodic_.shear,
            .virial = virial_on_,
            .record = record_contacts,
            .sphere_path = sphere_path,
            .speed_limit = speed_limit,
            .kick_later = domain_ ? domain_->kick_later().data() : nullptr};
}

template <int Dim>
typename Solver<Dim>::PassPath Solver<Dim>::pass_path() const {
    std::string_view law;
    std::visit([&](const auto& table) { law = std::decay_t<decltype(table)>::value_type::keyword; }, normal_);
    return {law, keyword(damping_mass_), frictional_, has_capsules_, !walls_.empty(),
            pass_.blocks_run(), pass_.sphere_blocks_run()};
}

template <int Dim>
void Solver<Dim>::run_pass(double v_max, double spin_max) {
    std::visit(
        [&](const auto& table) {
            using Normal = typename std::decay_t<decltype(table)>::value_type;
            auto sweep = [&]<bool Frictional, class DampingMass>() {
                if (has_capsules_)
                    ContactSweep<Dim, Normal, Frictional, DampingMass, true>(pass_inputs(), table, v_max, spin_max).run();
                else
                    ContactSweep<Dim, Normal, Frictional, DampingMass, false>(pass_inputs(), table, v_max, spin_max).run();
            };
            damping::with_policy(damping_mass_, [&]<class DampingMass>() {
                if (frictional_)
                    sweep.template operator()<true, DampingMass>();
                else
                    sweep.template operator()<false, DampingMass>();
            });
        },
        normal_);
}

}  // namespace rodem
