// SPDX-License-Identifier: MIT
// The closing half kick of a step, one function for the solver's loop and the force pass's
// (which kicks each body as soon as its force is whole). Included by solver_impl.hpp only.
#pragma once
#include <cmath>

#include "rodem/bodies.hpp"

namespace rodem::detail {

/// Closing half kick of mobile body b over h = dt/2 [s]: 0, 1 (faster than speed_limit [m/s]) or
/// 2 (non-finite). (Solver::closing_kick, and the pass's kick as soon as a body's force is whole.)
template <int Dim>
[[gnu::always_inline]] inline double closing_kick(Bodies<Dim>& B, int b, double h, double speed_limit) {
    using S = Space<Dim>;
    B.v[b] += (h * B.inv_mass[b]) * B.force[b];
    B.l[b] += h * B.torque[b];
    B.w[b] = S::apply(B.inv_inertia_world[b], B.l[b]);
    const double v2 = B.v[b].squaredNorm();
    if (!std::isfinite(v2 + S::dot(B.l[b], B.l[b]) + B.x[b].squaredNorm())) return 2.0;
    return v2 > speed_limit * speed_limit ? 1.0 : 0.0;
}

}  // namespace rodem::detail
