// SPDX-License-Identifier: MIT
#include "rodem/io/wall_forces_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "rodem/io/output.hpp"

namespace rodem {

template <int Dim>
std::string wall_force_rows(const Solver<Dim>& solver, int n_scene_walls) {
    using S = Space<Dim>;
    const auto& walls = solver.walls();
    std::vector<Eigen::Vector3d> f(n_scene_walls, Eigen::Vector3d::Zero()), tq(f);
    for (const auto& c : solver.recorded_contacts()) {
        if (c.body_j >= 0) continue;
        const auto& w = walls[c.sphere_j];
        const typename S::Vec force = c.normal_force + c.tangential_force;  // on the wall
        f[w.spec] += S::xyz(force);
        tq[w.spec] += S::angvel_xyz(S::cross(typename S::Vec(c.point - w.motion.center_at(solver.time())), force));
    }
    std::string o;
    for (int k = 0; k < n_scene_walls; ++k)
        o += fmt::format("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", solver.time(), k, f[k][0], f[k][1],
                         f[k][2], tq[k][0], tq[k][1], tq[k][2]);
    return o;
}

template <int Dim>
std::string contact_rows(const Solver<Dim>& solver) {
    using S = Space<Dim>;
    const auto& b = solver.bodies();
    std::string o;
    for (const auto& c : solver.recorded_contacts()) {
        const int a = b.id[c.body_i];
        const int other = c.body_j >= 0 ? b.id[c.body_j] : -1 - solver.walls()[c.sphere_j].spec;
        const Eigen::Vector3d x = S::xyz(c.point), n = S::xyz(c.normal);
        o += fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", a, other, x[0], x[1], x[2],
                         n[0], n[1], n[2], c.normal_force.dot(c.normal), c.tangential_force.norm());
    }
    return o;
}

WallForceSeries::WallForceSeries(std::filesystem::path file, long every,
                                 const std::vector<std::filesystem::path>& earlier, double t_restart)
    : file_(std::move(file)), every_(every) {
    if (every_ <= 0) return;
    const auto found =
        std::find_if(earlier.begin(), earlier.end(), [](const auto& f) { return std::filesystem::is_regular_file(f); });
    if (found == earlier.end()) return;
    std::ifstream in(*found);
    std::string line;
    if (!std::getline(in, line)) return;
    while (std::getline(in, line)) {
        std::istringstream row(line);
        double t = 0.0;
        char comma = 0;
        // Rows up to the checkpoint's time (written to 9 digits: a relative tolerance).
        if (!(row >> t >> comma) || t > t_restart * (1.0 + 1e-8) + 1e-300) break;
        rows_ += line + "\n";
    }
}

void WallForceSeries::write() const {
    if (every_ > 0) write_file_atomic(file_, std::string(wall_forces_header) + rows_);
}

template std::string wall_force_rows<2>(const Solver<2>&, int);
template std::string wall_force_rows<3>(const Solver<3>&, int);
template std::string contact_rows<2>(const Solver<2>&);
template std::string contact_rows<3>(const Solver<3>&);

}  // namespace rodem
