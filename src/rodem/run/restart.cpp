// SPDX-License-Identifier: MIT
#include "rodem/run/restart.hpp"

#include <fmt/format.h>

#include <functional>

#include <map>
#include <sstream>
#include <vector>

#include "rodem/contact/normal_laws.hpp"

namespace rodem {
namespace {

std::string num(double v) { return fmt::format("{:.17g}", v); }
std::string vec(const Vec3& v) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v[0], v[1], v[2]); }

void rod_lines(std::string& o, const std::string& k, const RodSpec& r) {
    o += fmt::format("{}.material = {}\n{}.model = {}\n{}.diameter = {}\n{}.spheres = {}\n{}.spacing = {}\n", k,
                     r.material, k, static_cast<int>(r.model), k, num(r.diameter), k, r.spheres, k, num(r.spacing));
    o += fmt::format("{}.length = {}\n{}.mass_properties = {}\n{}.position = {}\n{}.axis = {}\n", k, num(r.length), k,
                     static_cast<int>(r.mass_properties), k, vec(r.position), k, vec(r.axis));
    o += fmt::format("{}.velocity = {}\n{}.angular_velocity = {}\n{}.fixed = {}\n", k, vec(r.velocity), k,
                     vec(r.angular_velocity), k, r.fixed);
}

}  // namespace

std::string fixed_scene_text(const Scene& s, double t) {
    const auto& sim = s.simulation;
    std::string o = fmt::format(
        "simulation.dimension = {}\nsimulation.time_step = {}\nsimulation.steps_per_contact = {}\n"
        "simulation.gravity = {}\nsimulation.thickness = {}\nsimulation.skin = {}\nsimulation.skin_growth = {}\n"
        "simulation.impact_velocity = {}\nsimulation.sink = {}\nsimulation.scale = {}\n",
        sim.dimension, num(sim.time_step), num(sim.steps_per_contact), vec(sim.gravity), num(sim.thickness),
        num(sim.skin), num(sim.skin_growth), num(sim.impact_velocity), num(sim.sink), num(sim.scale));
    if (sim.any_periodic())  // (the box's state is the checkpoint's; these keys made it)
        o += fmt::format(
            "simulation.periodic = [{}, {}, {}]\nsimulation.box_min = {}\nsimulation.box_max = {}\n"
            "simulation.shear_rate = {}\nsimulation.shear_offset = {}\nsimulation.pressure = {}\n"
            "simulation.pressure_time = {}\n",
            sim.periodic[0], sim.periodic[1], sim.periodic[2], vec(sim.box_min), vec(sim.box_max),
            sim.shear ? num(sim.shear_rate) : "none", num(sim.shear_offset), num(sim.pressure), num(sim.pressure_time));
    if (sim.pressure > 0.0 && !sim.shear)  // (a control of every length: none before it existed)
        o += fmt::format("simulation.pressure_axes = {}\n", sim.pressure_each_axis ? "each" : "isotropic");
    o += fmt::format("material.count = {}\n", s.materials.size());
    for (std::size_t i = 0; i < s.materials.size(); ++i) {
        const auto& m = s.materials[i];
        const std::string k = fmt::format("material[{}]", i);
        o += fmt::format("{}.name = {}\n{}.density = {}\n{}.contact = {}\n", k, m.name, k, num(m.density), k,
                         NormalLaws::index_of(m.contact));
        // Every law's parameters (a material holds them all; the unused keep their defaults).
        NormalLaws::each([&](auto law) {
            for (const LawParam& p : decltype(law)::type::params) o += fmt::format("{}.{} = {}\n", k, p.key, num(m.*p.field));
        });
        o += fmt::format("{}.restitution = {}\n{}.friction = {}\n", k, num(m.restitution), k, num(m.friction));
        o += fmt::format("{}.damping_mass = {}\n{}.tangential_stiffness_ratio = {}\n{}.tangential_damping_ratio = {}\n",
                         k, static_cast<int>(m.damping_mass), k, num(m.tangential_stiffness_ratio), k,
                         num(m.tangential_damping_ratio));
    }
    o += fmt::format("rod.count = {}\n", s.rods.size());
    for (std::size_t i = 0; i < s.rods.size(); ++i) rod_lines(o, fmt::format("rod[{}]", i), s.rods[i]);
    o += fmt::format("wall.count = {}\n", s.walls.size());
    for (std::size_t i = 0; i < s.walls.size(); ++i) {
        const auto& w = s.walls[i];
        const std::string k = fmt::format("wall[{}]", i);
        o += fmt::format("{}.type = {}\n{}.material = {}\n{}.point = {}\n{}.normal = {}\n", k, static_cast<int>(w.type),
                         k, w.material, k, vec(w.point), k, vec(w.normal));
        std::string v;
        for (const auto& p : w.vertices) v += (v.empty() ? "" : ", ") + vec(p);
        if (w.is_mesh()) v = fmt::format("{} mesh vertices, hash {}", w.vertices.size(), std::hash<std::string>{}(v));
        o += fmt::format("{}.vertices = [{}]\n", k, v);
        // (Only for moving and mesh walls: the contract of other walls is as it was.)
        if (w.moves())
            o += fmt::format("{}.motion = {} {} {} {} {}\n", k, vec(w.velocity), vec(w.angular_velocity), vec(w.center),
                             vec(w.oscillation_amplitude), num(w.oscillation_frequency));
        if (w.is_mesh()) {
            std::string tris;
            for (const auto& tri : w.triangles) tris += fmt::format("{} {} {};", tri[0], tri[1], tri[2]);
            o += fmt::format("{}.mesh = {} scale {} offset {} triangles {}\n", k, w.file, num(w.scale), vec(w.offset),
                             std::hash<std::string>{}(tris));
        }
        // A wall still acting at t may be removed at any later time; one already removed stays so.
        o += fmt::format("{}.remove_at = {}\n", k, t < w.remove_at ? fmt::format("later than {}", num(t)) : num(w.remove_at));
    }
    o += fmt::format("source.count = {}\n", s.sources.size());
    for (std::size_t i = 0; i < s.sources.size(); ++i) {
        const auto& src = s.sources[i];
        const std::string k = fmt::format("source[{}]", i);
        rod_lines(o, k, src.rod);
        o += fmt::format("{}.rate = {}\n{}.start = {}\n{}.stop = {}\n{}.region_min = {}\n{}.region_max = {}\n", k,
                         num(src.rate), k, num(src.start), k, num(src.stop), k, vec(src.region_min), k,
                         vec(src.region_max));
        o += fmt::format("{}.seed = {}\n{}.axis = {}\n{}.max_angle = {}\n{}.gap = {}\n{}.max_tries = {}\n", k, src.seed,
                         k, vec(src.axis), k, num(src.max_angle), k, num(src.gap), k, src.max_tries);
    }
    return o;
}

std::string fixed_scene_differences(const std::string& checkpoint, const std::string& scene) {
    if (checkpoint == scene) return "";  // (the usual case: no maps of a long rod list)
    auto lines = [](const std::string& text) {
        std::map<std::string, std::string> m;
        std::istringstream in(text);
        for (std::string l; std::getline(in, l);) {
            const auto eq = l.find(" = ");
            if (eq != std::string::npos) m[l.substr(0, eq)] = l.substr(eq + 3);
        }
        return m;
    };
    const auto a = lines(checkpoint), b = lines(scene);
    std::vector<std::string> diffs;
    auto add = [&](const std::string& k, const std::string& va, const std::string& vb) {
        diffs.push_back(fmt::format("{} (checkpoint: {}, scene: {})", k, va, vb));
    };
    for (const auto& [k, v] : a) {
        const auto it = b.find(k);
        if (it == b.end())
            add(k, v, "absent");
        else if (it->second != v)
            add(k, v, it->second);
    }
    // (A key the checkpoint's text lacks was not fixed by the program that wrote it, as the box
    // keys of an older version's periodic checkpoint: its state is restored as it is.)
    constexpr std::size_t shown = 8;  // one line stays readable
    std::string o;
    for (std::size_t i = 0; i < diffs.size() && i < shown; ++i) o += (i ? "; " : "") + diffs[i];
    if (diffs.size() > shown) o += fmt::format("; and {} more", diffs.size() - shown);
    return o;
}

}  // namespace rodem
