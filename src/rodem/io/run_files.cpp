// SPDX-License-Identifier: MIT
#include "rodem/io/run_files.hpp"

#include <fmt/format.h>

#include <cmath>

#include "rodem/solver.hpp"

namespace rodem {

namespace {
/// The thread team's record (rodem/team.hpp): the steps and seconds each team size ran, and the
/// trials; empty sizes left out (one thread, or a fixed team, records none).
std::string team_json(const TeamChoice& c) {
    std::string sizes;
    for (std::size_t t = 1; t < c.steps_by_team().size(); ++t)
        if (c.steps_by_team()[t] > 0)
            sizes += fmt::format("{}{{\"threads\": {}, \"steps\": {}, \"seconds\": {:.6f}}}", sizes.empty() ? "" : ", ", t,
                                 c.steps_by_team()[t], c.seconds_by_team()[t]);
    return fmt::format("  \"team\": {{\"trials\": {}, \"trials_kept\": {}, \"trials_skipped\": {}, \"sizes\": [{}]}},\n",
                       c.trials(), c.trials_kept(), c.trials_skipped(), sizes);
}

/// A periodic box's bounds at the end [m], and with shear the image offset reduced into
/// [-L_x/2, L_x/2]: what a scene continuing this state needs (simulation.shear_offset).
template <int Dim>
std::string box_json(const Periodic<Dim>& per) {
    if (!per.any) return "";
    auto vec = [](const typename Space<Dim>::Vec& v) {
        std::string s;
        for (int a = 0; a < Dim; ++a) s += fmt::format("{}{:.17g}", a ? ", " : "", v[a]);
        return "[" + s + "]";
    };
    std::string s = fmt::format("  \"box_min\": {},\n  \"box_max\": {},\n", vec(per.lo), vec(per.hi));
    if (per.shear)
        s += fmt::format("  \"shear_offset\": {:.17g},\n",
                         std::remainder(per.offset, per.length(Periodic<Dim>::flow)));
    return s;
}
/// The force pass's compiled path (Solver::PassPath), and a short name of it.
template <int Dim>
std::string path_json(const typename Solver<Dim>::PassPath& p) {
    const double spheres = p.blocks > 0 ? static_cast<double>(p.sphere_blocks) / static_cast<double>(p.blocks) : 0.0;
    const std::string_view bodies = spheres == 1.0 ? "spheres" : p.capsules ? "capsules" : "rods";
    const std::string name = fmt::format("{}{}, {} damping mass, {}{}", p.law, p.friction ? " + friction" : "",
                                         p.damping_mass, bodies, p.walls ? " + walls" : "");
    return fmt::format("  \"path\": {{\"name\": \"{}\", \"law\": \"{}\", \"friction\": {}, \"damping_mass\": \"{}\", "
                       "\"capsules\": {}, \"walls\": {}, \"sphere_blocks\": {:.6g}}},\n",
                       name, p.law, p.friction, p.damping_mass, p.capsules, p.walls, spheres);
}
}  // namespace

template <int Dim>
std::string summary_json(const Solver<Dim>& solver, double wall_seconds, const std::string& extra) {
    const auto& b = solver.bodies();
    std::string s = fmt::format(
        "{{\n  \"dimension\": {},\n  \"steps\": {},\n  \"time\": {:.17g},\n  \"time_step\": {:.17g},\n"
        "  \"contact_time_min\": {:.17g},\n  \"stability_limit\": {:.17g},\n  \"wall_seconds\": {:.6f},\n"
        "  \"n_bodies\": {},\n  \"n_spheres\": {},\n  \"neighbor_builds\": {},\n{}  \"bodies\": [\n",
        Dim, solver.steps(), solver.time(), solver.dt(), solver.contact_time_min(), solver.stability_limit(),
        wall_seconds, b.n_bodies(), b.n_spheres(), solver.neighbors().n_builds,
        team_json(solver.team.choice()) + path_json<Dim>(solver.pass_path()) + box_json(solver.periodic()) + extra);
    const std::vector<int> order = b.by_id();
    for (std::size_t k = 0; k < order.size(); ++k) {
        const int i = order[k];
        const double perp = Space<Dim>::inertia_perp(b.inertia[i]), axial = Space<Dim>::inertia_axial(b.inertia[i]);
        s += fmt::format("    {{\"id\": {}, \"mass\": {:.17g}, \"inertia_perp\": {:.17g}, \"inertia_axial\": {:.17g}, "
                         "\"spheres\": {}, \"fixed\": {}}}{}\n",
                         b.id[i], b.mass[i], perp, axial, b.n_spheres_of(i), b.fixed[i] ? "true" : "false",
                         k + 1 < order.size() ? "," : "");
    }
    s += "  ]\n}\n";
    return s;
}

template <int Dim>
std::string walls_csv(const Solver<Dim>& solver) {
    std::string o = "wall,type,vertex,x,y,z,remove_at\n";
    for (const auto& w : solver.walls()) {
        auto row = [&](const char* type, int k, const typename Space<Dim>::Vec& p) {
            const Eigen::Vector3d x = Space<Dim>::xyz(p);
            o += fmt::format("{},{},{},{:.9g},{:.9g},{:.9g},{:.9g}\n", w.id, type, k, x[0], x[1], x[2], w.remove_at);
        };
        if (w.kind == WallKind::plane) {
            row("plane_point", 0, w.point);
            row("plane_normal", 1, w.normal);
        } else {
            for (std::size_t k = 0; k < w.vertices.size(); ++k) row(Space<Dim>::facet_kind, static_cast<int>(k), w.vertices[k]);
        }
    }
    return o;
}

template <int Dim>
std::string snapshot_csv(const Bodies<Dim>& b) {
    std::string o = "id,x0,y0,z0,x1,y1,z1,diameter\n";
    for (int i : b.by_id()) {
        const Eigen::Vector3d p = Space<Dim>::xyz(b.sphere_x[b.first_sphere[i]]);
        const Eigen::Vector3d q = Space<Dim>::xyz(b.sphere_x[b.first_sphere[i + 1] - 1]);
        o += fmt::format("{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", b.id[i], p[0], p[1], p[2], q[0], q[1], q[2],
                         b.shape[i].d);
    }
    return o;
}

template std::string summary_json<2>(const Solver<2>&, double, const std::string&);
template std::string summary_json<3>(const Solver<3>&, double, const std::string&);
template std::string walls_csv<2>(const Solver<2>&);
template std::string walls_csv<3>(const Solver<3>&);
template std::string snapshot_csv<2>(const Bodies<2>&);
template std::string snapshot_csv<3>(const Bodies<3>&);

}  // namespace rodem
