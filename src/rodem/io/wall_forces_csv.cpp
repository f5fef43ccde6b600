// SPDX-License-Identifier: MIT
#include "rodem/io/wall_forces_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <tuple>

#include "rodem/parallel/domain.hpp"

namespace rodem {

template <int Dim>
std::vector<ContactRecord<Dim>> contacts_by_id(const Solver<Dim>& solver) {
    // (A pair is computed from its lower id's side, NeighborList: already a < b.)
    std::vector<std::pair<int, ContactRecord<Dim>>> mine;
    for (const ContactRecord<Dim>& c : solver.recorded_contacts()) mine.emplace_back(c.body_i, c);
    // (Process 0 alone writes them: the frames' contacts, wall_forces.csv, contacts.csv.)
    if (const auto* domain = solver.domain()) mine = domain->root_by_id(mine);
    std::vector<ContactRecord<Dim>> rows;
    rows.reserve(mine.size());
    for (const auto& [id, c] : mine) rows.push_back(c);
    std::sort(rows.begin(), rows.end(), [](const ContactRecord<Dim>& a, const ContactRecord<Dim>& b) {
        return std::tie(a.body_i, a.body_j, a.sphere_i, a.sphere_j) < std::tie(b.body_i, b.body_j, b.sphere_i, b.sphere_j);
    });
    return rows;
}

template <int Dim>
std::string wall_force_rows(const std::vector<ContactRecord<Dim>>& by_id, const std::vector<Wall<Dim>>& walls,
                            double t, int n_scene_walls) {
    using S = Space<Dim>;
    std::vector<Eigen::Vector3d> f(n_scene_walls, Eigen::Vector3d::Zero()), tq(f);
    for (const auto& c : by_id) {
        if (c.body_j >= 0) continue;
        const auto& w = walls[c.sphere_j];
        const typename S::Vec force = c.normal_force + c.tangential_force;  // on the wall
        f[w.spec] += S::xyz(force);
        tq[w.spec] += S::angvel_xyz(S::cross(typename S::Vec(c.point - w.motion.center_at(t)), force));
    }
    std::string o;
    for (int k = 0; k < n_scene_walls; ++k)
        o += fmt::format("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", t, k, f[k][0], f[k][1], f[k][2],
                         tq[k][0], tq[k][1], tq[k][2]);
    return o;
}

template <int Dim>
std::string contact_rows(const std::vector<ContactRecord<Dim>>& by_id, const std::vector<Wall<Dim>>& walls) {
    using S = Space<Dim>;
    std::string o;
    for (const auto& c : by_id) {
        const int other = c.body_j >= 0 ? c.body_j : -1 - walls[c.sphere_j].spec;
        const Eigen::Vector3d x = S::xyz(c.point), n = S::xyz(c.normal);
        o += fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", c.body_i, other, x[0], x[1],
                         x[2], n[0], n[1], n[2], c.normal_force.dot(c.normal), c.tangential_force.norm());
    }
    return o;
}

template std::vector<ContactRecord<2>> contacts_by_id<2>(const Solver<2>&);
template std::vector<ContactRecord<3>> contacts_by_id<3>(const Solver<3>&);
template std::string wall_force_rows<2>(const std::vector<ContactRecord<2>>&, const std::vector<Wall<2>>&, double, int);
template std::string wall_force_rows<3>(const std::vector<ContactRecord<3>>&, const std::vector<Wall<3>>&, double, int);
template std::string contact_rows<2>(const std::vector<ContactRecord<2>>&, const std::vector<Wall<2>>&);
template std::string contact_rows<3>(const std::vector<ContactRecord<3>>&, const std::vector<Wall<3>>&);

}  // namespace rodem
