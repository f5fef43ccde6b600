// SPDX-License-Identifier: MIT
#include "rodem/io/stress_csv.hpp"

#include <fmt/format.h>


namespace rodem {

template <int Dim>
std::string stress_row(const Solver<Dim>& solver) {
    const BoxStress<Dim> s = box_stress(solver);
    const auto sig = s.total();
    // Symmetric part, padded to 3 x 3 (2D: the z row and column are zero).
    double m[3][3] = {};
    for (int a = 0; a < Dim; ++a)
        for (int b = 0; b < Dim; ++b) m[a][b] = 0.5 * (sig(a, b) + sig(b, a));
    return fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", solver.time(),
                       m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2], s.pressure, s.mu, s.inertial_number,
                       s.packing_fraction);
}

template std::string stress_row<2>(const Solver<2>&);
template std::string stress_row<3>(const Solver<3>&);

}  // namespace rodem
