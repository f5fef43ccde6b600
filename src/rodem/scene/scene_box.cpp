// SPDX-License-Identifier: MIT
#include "rodem/scene/scene_box.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace rodem {
namespace {
/// End-to-end length of a rod [m] and the bound of one of its spheres (radius plus half core).
double rod_length(const RodSpec& r) {
    if (r.model == RodModel::spherocylinder) return r.length + r.diameter;
    return r.spheres > 1 ? (r.spheres - 1) * r.spacing + r.diameter : r.diameter;
}
double sphere_bound(const RodSpec& r) {
    return 0.5 * r.diameter + (r.model == RodModel::spherocylinder ? 0.5 * r.length : 0.0);
}
}  // namespace

void check_box(const Scene& s) {
    const auto& sim = s.simulation;
    const int dim = sim.dimension;
    if (!sim.any_periodic()) {
        if (s.output.stress_every > 0)
            s.fail(s.output.line_stress_every, "output.stress_every", "needs a periodic box (simulation.periodic)");
        return;
    }
    std::vector<const RodSpec*> all;
    for (const auto& r : s.rods) all.push_back(&r);
    for (const auto& src : s.sources) all.push_back(&src.rod);
    double longest = 0.0, bound = 0.0, d_min = 1e300;
    for (const RodSpec* r : all)
        longest = std::max(longest, rod_length(*r)), bound = std::max(bound, sphere_bound(*r)),
        d_min = std::min(d_min, r->diameter);
    const double skin = sim.skin >= 0.0 ? sim.skin : 0.2 * d_min;
    const char* names = "xyz";
    for (int a = 0; a < dim; ++a) {
        if (!sim.periodic[a]) continue;
        const double l = sim.box_max[a] - sim.box_min[a];
        const double need = std::max(2.0 * (longest + skin), 3.0 * (2.0 * bound + skin));
        if (l < need)
            s.fail(sim.line_box_max, "simulation.box_max",
                   fmt::format("the periodic length along {} is {:.6g} m; it must be at least {:.6g} m (2 x (the "
                               "longest rod {:.6g} m + skin {:.6g} m), and 3 neighbour cells)",
                               names[a], l, need, longest, skin));
    }
    for (std::size_t k = 0; k < s.rods.size(); ++k) {
        const auto& r = s.rods[k];
        for (int a = 0; a < dim; ++a)
            if (sim.periodic[a] && !(r.position[a] >= sim.box_min[a] && r.position[a] < sim.box_max[a]))
                s.fail(r.line, fmt::format("rod[{}].position", k),
                       fmt::format("{} = {:.6g} m is outside the periodic box [{:.6g}, {:.6g})", names[a],
                                   r.position[a], sim.box_min[a], sim.box_max[a]));
    }
}

}  // namespace rodem
