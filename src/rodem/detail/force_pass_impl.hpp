// SPDX-License-Identifier: MIT
// Solver<Dim>'s force pass: set up (ForcePass::begin), the law, friction, damping-mass policy
// and geometry chosen once, then the contact loop (contact_sweep.hpp). Included by
// solver_impl.hpp only.
#pragma once
#include "rodem/contact/damping_mass.hpp"
#include "rodem/detail/contact_sweep.hpp"
#include "rodem/force_pass.hpp"

namespace rodem {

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
void Solver<Dim>::run_pass(double v_max, double spin_max) {
    std::visit(
        [&](const auto& table) {
            using Normal = typename std::decay_t<decltype(table)>::value_type;
            auto sweep = [&]<bool Frictional, class DampingMass>() {
                if (has_capsules_)
                    ContactSweep<Dim, Normal, Frictional, DampingMass, true>(*this, table, v_max, spin_max).run();
                else
                    ContactSweep<Dim, Normal, Frictional, DampingMass, false>(*this, table, v_max, spin_max).run();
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
