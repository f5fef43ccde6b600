// SPDX-License-Identifier: MIT
#include "rodem/io/wall_forces_csv.hpp"

#include <fmt/format.h>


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

template std::string wall_force_rows<2>(const Solver<2>&, int);
template std::string wall_force_rows<3>(const Solver<3>&, int);
template std::string contact_rows<2>(const Solver<2>&);
template std::string contact_rows<3>(const Solver<3>&);

}  // namespace rodem
