// SPDX-License-Identifier: MIT
#include "rodem/io/stress_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "rodem/io/output.hpp"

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

StressSeries::StressSeries(std::filesystem::path file, long every, const std::vector<std::filesystem::path>& earlier,
                           double t_restart)
    : file_(std::move(file)), every_(every) {
    if (every_ <= 0) return;
    const auto found = std::find_if(earlier.begin(), earlier.end(), [](const auto& f) { return std::filesystem::is_regular_file(f); });
    if (found == earlier.end()) return;
    std::ifstream in(*found);
    std::string line;
    if (!std::getline(in, line)) return;  // (no header: nothing to keep)
    while (std::getline(in, line)) {
        std::istringstream row(line);
        double t = 0.0;
        char comma = 0;
        // Rows up to the checkpoint's time (written to 9 digits: a relative tolerance).
        if (!(row >> t >> comma) || t > t_restart * (1.0 + 1e-8) + 1e-300) break;
        rows_ += line + "\n";
    }
}

void StressSeries::write() const {
    if (every_ > 0) write_file_atomic(file_, std::string(stress_header) + rows_);
}

}  // namespace rodem
