// SPDX-License-Identifier: MIT
// The stress tensor of a periodic box (Love-Weber / Irving-Kirkwood, e.g. Andreotti, Forterre &
// Pouliquen, Granular Media, sec. 2.3), compression positive:
//   sigma = (1/V) [ sum over pair contacts of f (x_j - x_i)^T + sum over bodies of m v' v'^T ],
// f the force on body j at the contact, x_j the centre of j's image that touches i, and v' a
// body's velocity relative to the shear profile (Periodic::profile). Pressure p = tr(sigma)/Dim;
// the macroscopic friction mu = -sign(gamma_dot) sigma_xz / p (x the flow, z the gradient axis;
// y in 2D); the inertial number I = |gamma_dot| d / sqrt(p / rho) with d and rho the bodies'
// mean diameter and mass-weighted density. In 2D the volume is the box area times the disks'
// thickness (the scene's, or the mean diameter), the same thickness their masses were taken with.
#pragma once
#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <vector>
#include <string>

#include "rodem/parallel/domain.hpp"
#include "rodem/solver.hpp"

namespace rodem {

template <int Dim>
struct BoxStress {
    using Mat = Eigen::Matrix<double, Dim, Dim>;
    Mat contact = Mat::Zero(), kinetic = Mat::Zero();  ///< [Pa]
    double pressure = 0.0;          ///< [Pa]
    double mu = 0.0;                ///< -sign(gamma_dot) sigma_xz / p
    double inertial_number = 0.0;   ///< I
    double packing_fraction = 0.0;  ///< solid volume / box volume
    Mat total() const { return contact + kinetic; }
};

/// The box's volume [m^3]: its lengths times the thickness for each dimension it lacks.
template <int Dim>
double box_volume(const Periodic<Dim>& p, double thickness) {
    double v = 1.0;
    for (int a = 0; a < Dim; ++a) v *= p.length(a);
    for (int a = Dim; a < 3; ++a) v *= thickness;
    return v;
}

/// The stress of the solver's box now; the contact part is that of its last force pass that
/// summed the pair moments (Solver::virial_every).
template <int Dim>
BoxStress<Dim> box_stress(const Solver<Dim>& solver) {
    using Mat = typename BoxStress<Dim>::Mat;
    const auto& B = solver.bodies();
    const auto& per = solver.periodic();
    double d_sum = 0.0, solid = 0.0, mass = 0.0, n = 0.0;
    Mat kin = Mat::Zero();
    // Per body, in index order (a distributed run's, of every process, in id order): its velocity
    // off the shear profile, mass, volume and diameter.
    struct Terms {
        typename Space<Dim>::Vec v;
        double mass, volume, d;
    };
    std::vector<std::pair<int, Terms>> terms;
    for (int b : B.mobile) {
        auto v = B.v[b];
        v[Periodic<Dim>::flow] -= per.profile(B.x[b][Periodic<Dim>::gradient]);
        terms.push_back({B.id[b], Terms{v, B.mass[b], solver.body_volume(b), B.shape[b].d}});
    }
    if (const auto* domain = solver.domain()) terms = domain->all_by_id(terms);
    for (const auto& [id, t] : terms) {
        kin.noalias() += t.mass * t.v * t.v.transpose();
        d_sum += t.d, solid += t.volume, mass += t.mass, n += 1.0;
    }
    BoxStress<Dim> s;
    const double d_mean = n > 0.0 ? d_sum / n : 0.0;
    const double thickness = solver.thickness() > 0.0 ? solver.thickness() : d_mean;
    const double volume = box_volume(per, thickness);
    s.contact = solver.pair_virial() / volume;
    s.kinetic = kin / volume;
    const Mat sig = s.total();
    s.pressure = sig.trace() / Dim;
    s.packing_fraction = solid / volume;
    const double rho = solid > 0.0 ? mass / solid : 0.0;
    if (s.pressure > 0.0) {
        constexpr int f = Periodic<Dim>::flow, g = Periodic<Dim>::gradient;
        const double tau = 0.5 * (sig(f, g) + sig(g, f));
        s.mu = -(per.shear_rate < 0.0 ? -1.0 : 1.0) * tau / s.pressure;
        s.inertial_number = std::abs(per.shear_rate) * d_mean / std::sqrt(s.pressure / rho);
    }
    return s;
}

}  // namespace rodem
