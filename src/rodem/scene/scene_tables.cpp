// SPDX-License-Identifier: MIT
// The readers of a scene's tables (scene_reader.hpp): each key's type, range and consistency with
// the keys before it, in the order of the file format.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>

#include "rodem/contact/normal_laws.hpp"
#include "rodem/mesh/mesh_file.hpp"
#include "rodem/scene/detail/scene_reader.hpp"

namespace rodem::scene_detail {
namespace {

double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// The periodic box keys of [simulation] (checked against the bodies by check_box).
void read_box(Reader& r, SimulationSpec& sim) {
    const int dim = sim.dimension;
    sim.line_periodic = r.line("periodic"), sim.line_box_min = r.line("box_min"), sim.line_box_max = r.line("box_max");
    sim.line_shear_rate = r.line("shear_rate"), sim.line_pressure = r.line("pressure");
    if (const toml::node* n = r.node("periodic")) {
        const toml::array* a = n->as_array();
        if (!a || static_cast<int>(a->size()) != dim)
            r.fail("periodic", fmt::format("expected an array of {} booleans (one per axis)", dim));
        for (int i = 0; i < dim; ++i) {
            if (!a->get(i)->is_boolean()) r.fail("periodic", "components must be true or false");
            sim.periodic[i] = a->get(i)->value<bool>().value();
        }
    }
    const bool any = sim.any_periodic();
    for (const char* k : {"box_min", "box_max"})
        if (r.has(k) && !any) r.fail(k, "only with a periodic axis (simulation.periodic)");
    if (any) {
        sim.box_min = r.vector("box_min", dim);
        sim.box_max = r.vector("box_max", dim);
        for (int a = 0; a < dim; ++a)
            if (!(sim.box_max[a] > sim.box_min[a]))
                r.fail("box_max", fmt::format("must exceed box_min along every axis (axis {}: {} <= {})", a,
                                              sim.box_max[a], sim.box_min[a]));
    }
    if (r.has("shear_rate")) {
        sim.shear_rate = r.number("shear_rate");
        sim.shear = true;
        if (!sim.periodic[0] || !sim.periodic[dim - 1])
            r.fail("shear_rate", fmt::format("needs periodic x and {} axes (flow and gradient)", dim == 3 ? "z" : "y"));
    }
    if (r.has("shear_offset")) {
        sim.shear_offset = r.number("shear_offset");
        if (!sim.shear) r.fail("shear_offset", "only with shear_rate");
    }
    if (r.has("pressure")) {
        sim.pressure = r.positive("pressure");
        bool every_axis = true;
        for (int a = 0; a < dim; ++a) every_axis = every_axis && sim.periodic[a];
        if (!sim.shear && !every_axis)
            r.fail("pressure", "only with shear_rate (the control moves the sheared box's height) or a box periodic "
                               "on every axis (the control moves every length)");
    }
    if (r.has("pressure_axes")) {
        sim.pressure_each_axis = r.choice("pressure_axes", {"isotropic", "each"}) == "each";
        if (!(sim.pressure > 0.0) || sim.shear) r.fail("pressure_axes", "only with pressure and without shear_rate");
    }
    if (r.has("pressure_time")) {
        sim.pressure_time = r.positive("pressure_time");
        if (!(sim.pressure > 0.0)) r.fail("pressure_time", "only with pressure");
    }
}

int material_index(const Scene& s, Reader& r) {
    const std::string name = r.string("material");
    for (std::size_t i = 0; i < s.materials.size(); ++i)
        if (s.materials[i].name == name) return static_cast<int>(i);
    r.fail("material", fmt::format("no [[material]] named \"{}\"", name));
}

/// Geometry and material of a rod: shared by [[rod]] and [[source]].
void read_rod_shape(const Scene& s, Reader& r, RodSpec& rod) {
    rod.material = material_index(s, r);
    const std::string model = r.choice("model", {"bumpy", "superposed", "sphere", "spherocylinder"}, "superposed");
    rod.diameter = r.positive("diameter");
    if (model == "spherocylinder") {
        rod.model = RodModel::spherocylinder;
        rod.length = r.non_negative("length");  // core length L between the cap centres
        rod.spheres = 1;
        rod.spacing = rod.diameter;
        for (const char* k : {"spheres", "spacing", "mass_properties"})
            if (r.has(k)) r.fail(k, "not used by model = \"spherocylinder\" (give diameter and length)");
    } else {
        if (r.has("length")) r.fail("length", "only for model = \"spherocylinder\" (give spheres and spacing)");
        const long n = r.integer("spheres", model == "sphere" ? 1 : std::optional<long>{});
        if (n < 1) r.fail("spheres", fmt::format("must be >= 1 (got {})", n));
        if (n > 100000) r.fail("spheres", "more than 100000 spheres in one rod");
        rod.spheres = static_cast<int>(n);
        if (model == "sphere") {
            rod.model = RodModel::sphere;
            if (n != 1) r.fail("spheres", "model = \"sphere\" has exactly 1 sphere");
            if (r.has("spacing")) r.fail("spacing", "not used by model = \"sphere\"");
            rod.spacing = rod.diameter;
        } else if (model == "bumpy") {
            rod.model = RodModel::bumpy;
            rod.spacing = r.positive("spacing", rod.diameter);
            if (std::abs(rod.spacing - rod.diameter) > 1e-12 * rod.diameter)
                r.fail("spacing", fmt::format("a bumpy rod has spacing = diameter ({}); got {} (use model = \"superposed\")",
                                              rod.diameter, rod.spacing));
        } else {
            rod.model = RodModel::superposed;
            rod.spacing = r.positive("spacing", n == 1 ? std::optional<double>(rod.diameter) : std::nullopt);
            if (rod.spacing > rod.diameter)
                r.fail("spacing", fmt::format("s = {} > d = {}: spheres of a rod must touch or overlap",
                                              rod.spacing, rod.diameter));
        }
        rod.mass_properties = r.choice("mass_properties", {"union", "sum"}, "union") == "union" ? MassModel::union_
                                                                                               : MassModel::sum;
    }
}

/// One parameter of the material's law, in its range.
double read_law_param(Reader& r, const LawParam& p) {
    const double v = r.number(p.key, p.is_required() ? std::nullopt : std::optional<double>(p.fallback));
    if (p.hi == LawParam::unbounded) {
        if (!(v > p.lo)) r.fail(p.key, fmt::format("must be > {} (got {})", p.lo, v));
    } else if (!(v > p.lo && v < p.hi)) {
        r.fail(p.key, fmt::format("must be in ({}, {}) (got {})", p.lo, p.hi, v));
    }
    return v;
}

/// The material's normal law (`contact`) and the keys that law declares; another law's keys are
/// refused.
void read_law(Reader& r, MaterialSpec& m) {
    const auto keywords = NormalLaws::keywords();
    m.contact = r.string("contact", std::string(keywords.front()));
    if (NormalLaws::index_of(m.contact) < 0) {
        std::string list;
        for (const auto k : keywords) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", k);
        r.fail("contact", fmt::format("\"{}\" is not one of {}", m.contact, list));
    }
    std::string own;  // the chosen law's required keys, for the refusal of another's
    NormalLaws::each([&](auto law) {
        using Law = typename decltype(law)::type;
        if (m.contact != Law::keyword) return;
        for (const LawParam& p : Law::params) {
            m.*p.field = read_law_param(r, p);
            if (p.is_required()) own += (own.empty() ? "" : ", ") + std::string(p.key);
        }
    });
    NormalLaws::each([&](auto law) {
        using Law = typename decltype(law)::type;
        if (m.contact == Law::keyword) return;
        for (const LawParam& p : Law::params)
            if (r.has(p.key) && !r.used(p.key))
                r.fail(p.key, fmt::format("not used by contact = \"{}\" (give {})", m.contact, own));
    });
}

void read_material(Scene& s, Reader& r) {
    MaterialSpec m;
    m.line = r.line();
    m.name = r.string("name");
    if (m.name.empty()) r.fail("name", "must not be empty");
    for (const auto& o : s.materials)
        if (o.name == m.name) r.fail("name", fmt::format("duplicate material name \"{}\"", m.name));
    m.density = r.positive("density");
    read_law(r, m);
    m.restitution = r.number("restitution");
    if (!(m.restitution > 0.0 && m.restitution <= 1.0))
        r.fail("restitution", fmt::format("must be in (0, 1] (got {})", m.restitution));
    m.friction = r.non_negative("friction", 0.0);
    const auto& dk = damping_mass_keywords;
    const std::string dm = r.choice("damping_mass", {dk[0], dk[1], dk[2]}, "contact");
    for (int k = 0; k < 3; ++k)
        if (dm == dk[k]) m.damping_mass = static_cast<DampingMassKind>(k);
    if (r.has("tangential_stiffness_ratio")) m.tangential_stiffness_ratio = r.positive("tangential_stiffness_ratio");
    m.tangential_damping_ratio = r.non_negative("tangential_damping_ratio", 0.0);
    r.finish();
    if (!s.materials.empty()) {
        if (m.contact != s.materials.front().contact)
            r.fail("contact", "all materials of a scene must use the same contact law");
        if (m.damping_mass != s.materials.front().damping_mass)
            r.fail("damping_mass", "all materials of a scene must use the same damping mass");
    }
    s.materials.push_back(m);
}

void read_rod(Scene& s, Reader& r) {
    const int dim = s.simulation.dimension;
    RodSpec rod;
    rod.line = r.line();
    read_rod_shape(s, r, rod);
    rod.position = r.vector("position", dim);
    rod.axis = r.vector("axis", dim, dim == 3 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
    if (norm(rod.axis) == 0.0) r.fail("axis", "must not be the zero vector");
    rod.velocity_given = r.has("velocity");
    rod.velocity = r.vector("velocity", dim, Vec3{0, 0, 0});
    if (dim == 3) {
        rod.angular_velocity = r.vector("angular_velocity", 3, Vec3{0, 0, 0});
    } else if (r.has("angular_velocity")) {
        rod.angular_velocity = {0, 0, r.number("angular_velocity")};
    }
    rod.fixed = r.boolean("fixed", false);
    r.finish();
    s.rods.push_back(rod);
}

void read_source(Scene& s, Reader& r) {
    const int dim = s.simulation.dimension;
    SourceSpec src;
    src.line = r.line();
    src.rod.line = src.line;
    read_rod_shape(s, r, src.rod);
    src.rate = r.positive("rate");
    src.start = r.non_negative("start", 0.0);
    src.stop = r.positive("stop");
    if (!(src.stop > src.start))
        r.fail("stop", fmt::format("must be after start = {} (got {})", src.start, src.stop));
    if (src.total() < 1) r.fail("rate", "pours no rod in [start, stop): (stop - start) * rate < 0.5");
    src.region_min = r.vector("region_min", dim);
    src.region_max = r.vector("region_max", dim);
    for (int a = 0; a < dim; ++a)
        if (!(src.region_max[a] >= src.region_min[a]))
            r.fail("region_max", fmt::format("component {} is below region_min's ({} < {})", a, src.region_max[a],
                                             src.region_min[a]));
    const long seed = r.integer("seed", 1);
    if (seed < 0) r.fail("seed", fmt::format("must be >= 0 (got {})", seed));
    src.seed = static_cast<std::uint64_t>(seed);
    src.rod.velocity_given = r.has("velocity");
    src.rod.velocity = r.vector("velocity", dim, Vec3{0, 0, 0});
    src.axis = r.vector("axis", dim, dim == 3 ? Vec3{0, 0, 1} : Vec3{0, 1, 0});
    if (norm(src.axis) == 0.0) r.fail("axis", "must not be the zero vector");
    src.max_angle = r.number("max_angle", 90.0);
    if (!(src.max_angle >= 0.0 && src.max_angle <= 90.0))
        r.fail("max_angle", fmt::format("must be in [0, 90] degrees (got {})", src.max_angle));
    src.gap = r.non_negative("gap", 0.05 * src.rod.diameter);
    const long tries = r.integer("max_tries", 20);
    if (tries < 1 || tries > 100000) r.fail("max_tries", fmt::format("must be in [1, 100000] (got {})", tries));
    src.max_tries = static_cast<int>(tries);
    r.finish();
    s.sources.push_back(src);
}

/// A polygon wall's corners: at least 3, in one plane, convex and in order.
void check_polygon(Reader& r, const std::vector<Vec3>& vertices) {
    const std::size_t nv = vertices.size();
    if (nv < 3) r.fail("vertices", "a polygon needs at least 3 vertices");
    Vec3 nrm{0, 0, 0};
    for (std::size_t k = 0; k < nv; ++k) {
        const Vec3 c = cross(vertices[k], vertices[(k + 1) % nv]);
        for (int a = 0; a < 3; ++a) nrm[a] += c[a];
    }
    const double area2 = norm(nrm);
    double size = 0.0;
    for (const auto& v : vertices) size = std::max(size, norm(sub(v, vertices[0])));
    if (area2 <= 1e-12 * size * size) r.fail("vertices", "degenerate polygon (zero area)");
    for (auto& c : nrm) c /= area2;
    for (std::size_t k = 0; k < nv; ++k) {
        if (std::abs(dot(sub(vertices[k], vertices[0]), nrm)) > 1e-9 * size)
            r.fail("vertices", fmt::format("vertex {} is not in the polygon's plane", k));
        const Vec3 e1 = sub(vertices[(k + 1) % nv], vertices[k]);
        const Vec3 e2 = sub(vertices[(k + 2) % nv], vertices[(k + 1) % nv]);
        if (dot(cross(e1, e2), nrm) < -1e-12 * size * size)
            r.fail("vertices", "polygon is not convex (or its vertices are out of order)");
    }
}

/// A wall's prescribed motion (all optional: a wall stands still by default).
void read_motion(Reader& r, WallSpec& w, int dim) {
    const Vec3 zero{0, 0, 0};
    w.velocity = r.vector("velocity", dim, zero);
    if (dim == 2) {
        if (r.has("angular_velocity")) w.angular_velocity[2] = r.number("angular_velocity");
    } else {
        w.angular_velocity = r.vector("angular_velocity", 3, zero);
    }
    w.center = r.vector("center", dim, zero);
    w.oscillation_amplitude = r.vector("oscillation_amplitude", dim, zero);
    w.oscillation_frequency = r.non_negative("oscillation_frequency", 0.0);
    if (r.has("oscillation_amplitude") != r.has("oscillation_frequency"))
        r.fail(r.has("oscillation_amplitude") ? "oscillation_frequency" : "oscillation_amplitude",
               "missing (an oscillation needs both its amplitude and its frequency)");
    for (const Vec3* v : {&w.velocity, &w.angular_velocity, &w.center, &w.oscillation_amplitude})
        for (double c : *v)
            if (!std::isfinite(c)) r.fail("velocity", "motion values must be finite");
}

/// A mesh wall: its triangles from `file` (relative to the scene's folder), scaled and offset.
void read_mesh(Scene& s, Reader& r, WallSpec& w) {
    w.file = r.string("file");
    if (w.file.empty()) r.fail("file", "must not be empty");
    w.scale = r.positive("scale", 1.0);
    if (!std::isfinite(w.scale)) r.fail("scale", "must be finite");
    w.offset = r.vector("offset", 3, Vec3{0, 0, 0});
    std::filesystem::path p(w.file);
    if (p.is_relative()) p = std::filesystem::path(s.path).parent_path() / p;
    try {
        MeshData m = read_mesh_file(p.string(), w.scale, w.offset);
        w.vertices = std::move(m.vertices);
        w.triangles = std::move(m.triangles);
    } catch (const std::runtime_error& e) {
        r.fail("file", fmt::format("{}: {}", w.file, e.what()));
    }
}

void read_wall(Scene& s, Reader& r) {
    const int dim = s.simulation.dimension;
    WallSpec w;
    w.line = r.line();
    const std::string type = r.choice("type", {"plane", "polygon", "segment", "mesh"});
    w.material = material_index(s, r);
    if (r.has("remove_at")) w.remove_at = r.non_negative("remove_at");
    read_motion(r, w, dim);
    if (type == "plane") {
        w.type = WallKind::plane;
        w.point = r.vector("point", dim);
        w.normal = r.vector("normal", dim);
        if (norm(w.normal) == 0.0) r.fail("normal", "must not be the zero vector");
    } else if (type == "mesh") {
        w.type = WallKind::facet;
        if (dim != 3) r.fail("type", "mesh walls are for dimension = 3");
        read_mesh(s, r, w);
    } else {
        w.type = WallKind::facet;
        if (type == "polygon" && dim != 3) r.fail("type", "polygon walls are for dimension = 3 (use segment)");
        if (type == "segment" && dim != 2) r.fail("type", "segment walls are for dimension = 2 (use polygon)");
        const toml::node* vn = r.node("vertices");
        if (!vn) r.fail("vertices", "missing (required)");
        const toml::array* va = vn->as_array();
        if (!va) r.fail("vertices", "expected an array of points");
        for (const auto& e : *va) w.vertices.push_back(r.as_vector(e, "vertices", dim));
        if (type == "segment") {
            if (w.vertices.size() != 2) r.fail("vertices", "a segment has exactly 2 vertices");
            if (norm(sub(w.vertices[1], w.vertices[0])) == 0.0) r.fail("vertices", "degenerate segment (zero length)");
        } else {
            check_polygon(r, w.vertices);
        }
    }
    r.finish();
    s.walls.push_back(w);
}

}  // namespace

void read_simulation(Scene& s, const toml::table& table) {
    Reader r(s, table, "simulation", "simulation");
    auto& sim = s.simulation;
    const long dim = r.integer("dimension");
    if (dim != 2 && dim != 3) r.fail("dimension", fmt::format("must be 2 or 3 (got {})", dim));
    sim.dimension = static_cast<int>(dim);
    sim.duration = r.positive("duration");
    sim.time_step = r.non_negative("time_step", 0.0);
    sim.line_time_step = r.line("time_step");
    sim.line = r.line(), sim.line_duration = r.line("duration"), sim.line_steps_per_contact = r.line("steps_per_contact");
    sim.steps_per_contact = r.positive("steps_per_contact", 50.0);
    sim.start_overlap = r.positive("start_overlap", sim.start_overlap);
    if (sim.start_overlap >= 0.1) r.fail("start_overlap", fmt::format("must be < 0.1, the overlap guard (got {})", sim.start_overlap));
    sim.gravity = r.vector("gravity", sim.dimension, Vec3{0, 0, 0});
    if (sim.dimension == 3 && r.has("thickness")) r.fail("thickness", "only for dimension = 2");
    if (r.has("thickness")) sim.thickness = r.positive("thickness");  // absent: each rod's diameter
    if (r.has("skin")) sim.skin = r.non_negative("skin");
    sim.skin_growth = r.positive("skin_growth", sim.skin_growth);
    if (sim.skin_growth < 1.0) r.fail("skin_growth", fmt::format("must be >= 1 (got {})", sim.skin_growth));
    if (r.has("impact_velocity")) sim.impact_velocity = r.positive("impact_velocity");
    if (r.has("sink")) sim.sink = r.number("sink");
    sim.scale = r.positive("scale", 1.0);
    read_box(r, sim);
    r.finish();
}

void read_output(Scene& s, const toml::table& table) {
    Reader r(s, table, "output", "output");
    s.output.line = r.line(), s.output.line_every = r.line("every"), s.output.line_vtk_every = r.line("vtk_every");
    s.output.line_checkpoint_every = r.line("checkpoint_every"), s.output.line_stats_every = r.line("stats_every");
    s.output.directory = r.string("directory", "out");
    if (s.output.directory.empty()) r.fail("directory", "must not be empty");
    const long every = r.integer("every", 0);
    if (every < 0) r.fail("every", "must be >= 0");
    s.output.every = static_cast<int>(every);
    s.output.vtk_every = r.non_negative("vtk_every", 0.0);
    s.output.checkpoint_every = r.non_negative("checkpoint_every", 0.0);
    s.output.stats_every = r.non_negative("stats_every", 0.0);
    const long stress_every = r.integer("stress_every", 0);
    if (stress_every < 0) r.fail("stress_every", "must be >= 0");
    s.output.stress_every = static_cast<int>(stress_every);
    s.output.line_stress_every = r.line("stress_every");
    const long wall_forces_every = r.integer("wall_forces_every", 0);
    if (wall_forces_every < 0) r.fail("wall_forces_every", "must be >= 0");
    s.output.wall_forces_every = static_cast<int>(wall_forces_every);
    s.output.contact_forces = r.boolean("contact_forces", false);
    if (r.has("outlet_height")) s.output.outlet_height = r.number("outlet_height");
    if (const toml::node* n = r.node("snapshots")) {
        const toml::array* a = n->as_array();
        if (!a) r.fail("snapshots", "expected an array of times [s]");
        for (const auto& e : *a) {
            if (!e.is_number()) r.fail("snapshots", "times must be numbers");
            const double t = as_double(e);
            if (!(t >= 0.0) || !std::isfinite(t)) r.fail("snapshots", fmt::format("times must be >= 0 (got {})", t));
            // (A duration shortened by --set, line 0, leaves the file's later snapshots unwritten.)
            if (t > s.simulation.duration && (s.simulation.line_duration > 0 || r.line("snapshots") == 0))
                r.fail("snapshots", fmt::format("{} s is beyond simulation.duration = {} s", t, s.simulation.duration));
            s.output.snapshots.push_back(t);
        }
    }
    r.finish();
}

namespace {
/// Reads each table of an array of tables `name` with read(s, reader).
template <class Read>
void read_each(Scene& s, const std::vector<const toml::table*>& tables, const char* name, Read read) {
    for (std::size_t i = 0; i < tables.size(); ++i) {
        Reader r(s, *tables[i], name, fmt::format("{}[{}]", name, i));
        read(s, r);
    }
}
}  // namespace

void read_materials(Scene& s, const std::vector<const toml::table*>& tables) {
    if (tables.empty()) s.fail(0, "material", "at least one [[material]] is required");  // (no line)
    read_each(s, tables, "material", read_material);
}
void read_rods(Scene& s, const std::vector<const toml::table*>& tables) { read_each(s, tables, "rod", read_rod); }
void read_sources(Scene& s, const std::vector<const toml::table*>& tables) {
    read_each(s, tables, "source", read_source);
}
void read_walls(Scene& s, const std::vector<const toml::table*>& tables) { read_each(s, tables, "wall", read_wall); }

void apply_scale(Scene& s) {
    const int dim = s.simulation.dimension;
// --scale: more rods, same shapes. Lengths of the container grow by scale^(1/dim) about the
// origin (put the outlet there), so the fill height stays alike.
if (s.simulation.scale != 1.0) {
    const double f = std::pow(s.simulation.scale, 1.0 / dim);
    auto stretch = [&](Vec3& v) { for (auto& c : v) c *= f; };
    for (auto& w : s.walls) {
        stretch(w.point), stretch(w.center);
        for (auto& v : w.vertices) stretch(v);
    }
    for (auto& src : s.sources) {
        stretch(src.region_min), stretch(src.region_max);
        src.rate *= s.simulation.scale;
    }
    s.simulation.sink *= f;
    s.output.outlet_height *= f;
    for (std::size_t k = 0; k < s.sources.size(); ++k)
        if (s.sources[k].total() < 1)
            s.fail(s.simulation.line, "simulation.scale",
                   fmt::format("{:.4g} leaves source[{}] no rod to pour (rate x (stop - start) < 0.5)",
                               s.simulation.scale, k));
}
}

}  // namespace rodem::scene_detail
