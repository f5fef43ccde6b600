// SPDX-License-Identifier: MIT
#include "rodem/scene_toml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <toml++/toml.h>

#include "rodem/scene_box.hpp"

namespace rodem {
namespace {

/// A number node as a double: integers too, also those beyond 2^53 that toml++ will not convert
/// exactly (value<double>() is empty for them).
double as_double(const toml::node& n) {
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    return n.as_floating_point()->get();
}

// The keys a scene may hold: the loader accepts no other (Reader checks every key it reads
// against this table), and docs/scenes.md is generated from it. A new key goes here first.
constexpr std::string_view dim_vec = "array of dimension numbers";
const std::vector<SceneKey> key_table = [] {
    std::vector<SceneKey> k = {
        {"simulation", "dimension", "integer", "", "2 or 3", "required",
         "2: disks in the x-y plane (vertical y); 3: spheres in space (vertical z)."},
        {"simulation", "duration", "number", "s", "> 0", "required", "Simulated time."},
        {"simulation", "time_step", "number", "s", ">= 0", "0",
         "dt; 0 = automatic: the shortest contact time of the scene / `steps_per_contact`. A step above the "
         "stability limit is refused unless `rodem run --allow-unstable`."},
        {"simulation", "steps_per_contact", "number", "", "> 0", "50",
         "Steps per shortest contact time, for the automatic time step."},
        {"simulation", "gravity", dim_vec, "m/s^2", "", "zero", "Gravitational acceleration."},
        {"simulation", "thickness", "number", "m", "> 0", "each rod's own diameter",
         "2D only: out-of-plane thickness of the disks, for masses and inertias."},
        {"simulation", "skin", "number", "m", ">= 0", "0.2 x the smallest diameter", "Neighbour-list skin."},
        {"simulation", "skin_growth", "number", "", ">= 1", "16",
         "Largest per-body skin, in skins: a fast body with few neighbours gets a skin grown with its speed. "
         "1 = one skin for all."},
        {"simulation", "impact_velocity", "number", "m/s", "> 0", "estimated from the scene",
         "Impact speed used for the Hertz contact times (automatic time step)."},
        {"simulation", "sink", "number", "m", "", "none",
         "Rods whose centre falls below this height (y in 2D, z in 3D) are removed and counted as discharged."},
        {"simulation", "scale", "number", "", "> 0", "1",
         "Size factor (`rodem run --scale`): source rates times scale; walls, source regions, `sink` and "
         "`outlet_height` stretched about the origin by scale^(1/dimension)."},
        {"simulation", "periodic", "array of dimension booleans", "", "", "all false",
         "Periodic axes of the box [`box_min`, `box_max`) (e.g. [true, true, false]): a body leaving through a face "
         "re-enters through the opposite one, contacts across use the nearest image. Rod centres must start inside; "
         "each periodic length at least 2 x (the longest rod + skin) and 3 neighbour cells (2 x the largest sphere "
         "or capsule bound + skin). Outputs hold wrapped positions and, in "
         "`bodies.csv`, the unwrapped ones (`xu, yu, zu`)."},
        {"simulation", "box_min", dim_vec, "m", "< box_max", "required with periodic", "Lower corner of the periodic box."},
        {"simulation", "box_max", dim_vec, "m", "> box_min", "required with periodic", "Upper corner of the periodic box."},
        {"simulation", "shear_rate", "number", "1/s", "", "no shear",
         "Lees-Edwards simple shear gamma_dot: flow along x, gradient along the vertical (y in 2D, z in 3D), both "
         "periodic. The images across the vertical faces move by gamma_dot L t; bodies start with the shear profile "
         "(zero at mid-height) added to their velocity."},
        {"simulation", "pressure", "number", "Pa", "> 0", "constant volume",
         "With `shear_rate`: constant pressure by a control of the box height (strain rate (p - pressure) / "
         "(pressure x `pressure_time`)); the bodies' heights follow affinely."},
        {"simulation", "pressure_time", "number", "s", "> 0", "20 d sqrt(rho / pressure)",
         "Time of the pressure control (d: the thinnest rod, rho: the first material's density)."},

        {"output", "directory", "string", "", "not empty", "\"out\"", "Output folder (`rodem run --out` overrides it)."},
        {"output", "every", "integer", "steps", ">= 0", "0", "Steps between rows of `bodies.csv`; 0 = no `bodies.csv`."},
        {"output", "vtk_every", "number", "s", ">= 0", "0",
         "Simulated time between ParaView frames (`vtk/*.vtp` and `rods.pvd`); 0 = none."},
        {"output", "checkpoint_every", "number", "s", ">= 0", "0",
         "Simulated time between checkpoints (`checkpoints/t_*.ckpt`, for `rodem run --restart`); 0 = none."},
        {"output", "stats_every", "number", "s", ">= 0", "0",
         "Simulated time between rows of `discharge.csv` and `orientation.csv`; 0 = none."},
        {"output", "outlet_height", "number", "m", "", "the `sink` height",
         "Rods whose centre is above this height count as in the hopper (`in_hopper_count`)."},
        {"output", "stress_every", "integer", "steps", ">= 0", "0",
         "Steps between rows of `stress.csv` (a periodic box): `t, sxx, syy, szz, sxy, sxz, syz, pressure, mu, I, "
         "packing_fraction`, the Love-Weber stress (contacts and velocity fluctuations) [Pa], compression positive; "
         "mu = -sxz / pressure (sxy in 2D), I = gamma_dot d / sqrt(pressure / rho); 0 = none."},
        {"output", "snapshots", "array of numbers", "s", "each >= 0", "none",
         "Times of rod snapshots (`snapshots/rods_t*.csv`)."},

        {"material", "name", "string", "", "unique", "required", "Name that rods, sources and walls refer to."},
        {"material", "density", "number", "kg/m^3", "> 0", "required", "Density of the rods."},
        {"material", "contact", "string", "", "\"linear\", \"hertz\"", "\"linear\"",
         "Normal contact law; every material of a scene uses the same one."},
        {"material", "stiffness", "number", "N/m", "> 0", "required with linear",
         "k_n of the linear spring (linear only)."},
        {"material", "youngs_modulus", "number", "Pa", "> 0", "required with hertz", "Young's modulus E (hertz only)."},
        {"material", "poisson_ratio", "number", "", "(-1, 0.5)", "0.3", "Poisson's ratio nu (hertz only)."},
        {"material", "restitution", "number", "", "(0, 1]", "required",
         "Coefficient of restitution e; the normal damping is derived from it. A pair of materials uses the "
         "geometric mean."},
        {"material", "friction", "number", "", ">= 0", "0",
         "Coulomb friction coefficient mu (pairs: geometric mean); 0 everywhere skips the tangential force."},
        {"material", "damping_mass", "string", "", "\"contact\", \"body\", \"isolated\"", "\"contact\"",
         "Mass the dashpot is tuned for: the effective mass at the contact point, shared by the sphere contacts "
         "two bodies have at once (compound contacts, docs/model.md); the bodies' reduced mass; or the contact "
         "point's with every sphere contact tuned alone (for comparison). Every material of a scene uses the "
         "same one."},
        {"material", "tangential_stiffness_ratio", "number", "", "> 0", "2/7 (linear), 2(1-nu)/(2-nu) (hertz)",
         "k_t / k_n of the tangential spring."},
        {"material", "tangential_damping_ratio", "number", "", ">= 0", "0", "gamma_t / gamma_n."},
    };
    // The shape of a rod: the same keys for [[rod]] and [[source]].
    for (const std::string_view t : {"rod", "source"}) {
        const std::vector<SceneKey> shape = {
            {t, "material", "string", "", "a material's name", "required", "Material of the rod."},
            {t, "model", "string", "", "\"superposed\", \"bumpy\", \"sphere\", \"spherocylinder\"", "\"superposed\"",
             "Body model ([model.md](model.md)): superposed spheres (s <= d), bumpy (s = d), one sphere, or a "
             "capsule."},
            {t, "diameter", "number", "m", "> 0", "required", "d, diameter of the spheres (or of the capsule)."},
            {t, "spheres", "integer", "", "1 to 100000", "required (1 for sphere)",
             "N, spheres per rod; sphere: exactly 1; not for spherocylinder."},
            {t, "spacing", "number", "m", "> 0, <= diameter", "the diameter for bumpy and for N = 1, else required",
             "s, distance between neighbouring sphere centres; bumpy: s = d; not for sphere or spherocylinder."},
            {t, "length", "number", "m", ">= 0", "required for spherocylinder",
             "L, core length between the cap centres (spherocylinder only)."},
            {t, "mass_properties", "string", "", "\"union\", \"sum\"", "\"union\"",
             "union: the exact volume of the union of the spheres; sum: N whole spheres (the paper's Eq. 1). "
             "Not for spherocylinder (exact capsule)."},
        };
        k.insert(k.end(), shape.begin(), shape.end());
        if (t == "rod") {
            k.insert(k.end(), {
                {"rod", "position", dim_vec, "m", "", "required", "Centre of mass."},
                {"rod", "axis", dim_vec, "", "not zero", "[0, 0, 1] (3D), [1, 0] (2D)", "Axis direction (any length)."},
                {"rod", "velocity", dim_vec, "m/s", "", "zero", "Velocity of the centre of mass."},
                {"rod", "angular_velocity", "3 numbers (3D), a number (2D)", "rad/s", "", "zero", "Angular velocity."},
                {"rod", "fixed", "boolean", "", "", "false", "Immobile body (fixed bodies never touch each other)."},
            });
        }
    }
    k.insert(k.end(), {
        {"source", "rate", "number", "rods/s", "> 0", "required",
         "Rods poured per second (times `simulation.scale`); (stop - start) x rate, rounded, rods in all."},
        {"source", "start", "number", "s", ">= 0", "0", "Time the pouring starts."},
        {"source", "stop", "number", "s", "> start", "required", "Time the pouring stops."},
        {"source", "region_min", dim_vec, "m", "", "required", "Lower corner of the box of the rod centres."},
        {"source", "region_max", dim_vec, "m", ">= region_min", "required", "Upper corner of that box."},
        {"source", "seed", "integer", "", ">= 0", "1", "Seed of the random centres and orientations."},
        {"source", "velocity", dim_vec, "m/s", "", "zero", "Velocity of each poured rod."},
        {"source", "axis", dim_vec, "", "not zero", "[0, 0, 1] (3D), [0, 1] (2D)",
         "Preferred axis direction (see `max_angle`)."},
        {"source", "max_angle", "number", "deg", "[0, 90]", "90",
         "Largest angle of a poured rod's axis line to `axis`; 90 = isotropic."},
        {"source", "gap", "number", "m", ">= 0", "0.05 x diameter", "Clearance to everything at insertion."},
        {"source", "max_tries", "integer", "", "1 to 100000", "20",
         "Random places tried per rod and step; a rod that finds none waits for a later step, and is dropped "
         "(counted) if the source stops first."},

        {"wall", "type", "string", "", "\"plane\", \"polygon\", \"segment\"", "required",
         "plane: infinite plane (3D) or line (2D), pushing towards `normal`; polygon: finite convex polygon (3D); "
         "segment: finite segment (2D)."},
        {"wall", "material", "string", "", "a material's name", "required", "Material of the wall."},
        {"wall", "remove_at", "number", "s", ">= 0", "never", "The wall stops acting at t >= remove_at (an outlet that opens)."},
        {"wall", "point", dim_vec, "m", "", "required for plane", "A point of the plane (plane only)."},
        {"wall", "normal", dim_vec, "", "not zero", "required for plane", "Normal, towards the bodies (plane only)."},
        {"wall", "vertices", "array of points", "m", "polygon: >= 3, planar, convex, in order; segment: 2, distinct",
         "required for polygon and segment", "Corners (polygon, segment only)."},
    });
    return k;
}();

bool listed(std::string_view table, std::string_view name) {
    for (const auto& k : key_table)
        if (k.table == table && k.name == name) return true;
    return false;
}

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

/// Reads the keys of one table, remembering which it used, so what is left is unknown.
class Reader {
  public:
    Reader(const Scene& scene, const toml::table& t, std::string_view table, std::string prefix)
        : scene_(scene), t_(t), table_(table), prefix_(std::move(prefix)) {}

    int line() const { return line_of(t_); }
    std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
    [[noreturn]] void fail(const std::string& k, const std::string& problem) const {
        const toml::node* n = t_.get(k);
        scene_.fail(n ? line_of(*n) : line(), key(k), problem);
    }
    bool has(const std::string& k) const { return t_.contains(checked(k)); }
    int line(const std::string& k) const {
        const toml::node* n = t_.get(k);
        return n ? line_of(*n) : line();
    }

    const toml::node* node(const std::string& k) {
        used_.insert(checked(k));
        return t_.get(k);
    }

    double number(const std::string& k, std::optional<double> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_number()) fail(k, "expected a number");
        const double v = as_double(*n);
        if (!std::isfinite(v)) fail(k, "must be finite");
        return v;
    }
    double positive(const std::string& k, std::optional<double> def = {}) {
        const double v = number(k, def);
        if (!(v > 0.0)) fail(k, fmt::format("must be > 0 (got {})", v));
        return v;
    }
    double non_negative(const std::string& k, std::optional<double> def = {}) {
        const double v = number(k, def);
        if (v < 0.0) fail(k, fmt::format("must be >= 0 (got {})", v));
        return v;
    }
    long integer(const std::string& k, std::optional<long> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_integer()) fail(k, "expected an integer");
        return n->value<int64_t>().value();
    }
    bool boolean(const std::string& k, bool def) {
        const toml::node* n = node(k);
        if (!n) return def;
        if (!n->is_boolean()) fail(k, "expected true or false");
        return n->value<bool>().value();
    }
    std::string string(const std::string& k, std::optional<std::string> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_string()) fail(k, "expected a string");
        return n->value<std::string>().value();
    }
    std::string choice(const std::string& k, std::initializer_list<const char*> options,
                       std::optional<std::string> def = {}) {
        const std::string v = string(k, def);
        std::string list;
        for (const char* o : options) {
            if (v == o) return v;
            list += (list.empty() ? "\"" : ", \"") + std::string(o) + "\"";
        }
        fail(k, fmt::format("\"{}\" is not one of {}", v, list));
    }
    /// A vector of exactly dim numbers.
    Vec3 vector(const std::string& k, int dim, std::optional<Vec3> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        return as_vector(*n, k, dim);
    }
    Vec3 as_vector(const toml::node& n, const std::string& k, int dim) const {
        const toml::array* a = n.as_array();
        if (!a) fail(k, fmt::format("expected an array of {} numbers", dim));
        if (static_cast<int>(a->size()) != dim)
            fail(k, fmt::format("expected {} components for dimension {} (got {})", dim, dim, a->size()));
        Vec3 v{0, 0, 0};
        for (int i = 0; i < dim; ++i) {
            const toml::node& e = *a->get(i);
            if (!e.is_number()) fail(k, "components must be numbers");
            v[i] = as_double(e);
            if (!std::isfinite(v[i])) fail(k, "components must be finite");
        }
        return v;
    }

    /// Every key not read is unknown.
    void finish() const {
        for (auto&& [k, v] : t_) {
            const std::string name(k.str());
            if (!used_.count(name))
                scene_.fail(line_of(v), key(name), "unknown key");
        }
    }

  private:
    const Scene& scene_;
    const toml::table& t_;
    std::string_view table_;
    std::string prefix_;

    /// A key the loader reads must be in the key table: otherwise the loader would accept a key
    /// that docs/scenes.md does not list (a programming error, caught by the tests).
    const std::string& checked(const std::string& k) const {
        if (!listed(table_, k))
            throw std::logic_error(fmt::format("scene key table lacks [{}] {}", table_, k));
        return k;
    }
    std::set<std::string> used_;
};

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
    if (r.has("pressure")) {
        sim.pressure = r.positive("pressure");
        if (!sim.shear) r.fail("pressure", "only with shear_rate (the control moves the sheared box's height)");
    }
    if (r.has("pressure_time")) {
        sim.pressure_time = r.positive("pressure_time");
        if (!(sim.pressure > 0.0)) r.fail("pressure_time", "only with pressure");
    }
}

double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void apply_override(toml::table& root, const std::string& ov) {
    const auto eq = ov.find('=');
    if (eq == std::string::npos || eq == 0)
        throw SceneError(fmt::format("--set {}: expected key=value", ov));
    const std::string key = ov.substr(0, eq);
    toml::table value_table;
    try {
        value_table = toml::parse("v = " + ov.substr(eq + 1));
    } catch (const toml::parse_error& e) {
        throw SceneError(fmt::format("--set {}: the value is not TOML: {}", ov, e.description()));
    }
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    toml::table* t = &root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        toml::node* n = t->get(parts[i]);
        if (n && n->is_array()) {  // array of tables: the next part is the index
            toml::array& arr = *n->as_array();
            std::size_t idx = 0;
            try {
                idx = std::stoul(parts[++i]);
            } catch (...) {
                throw SceneError(fmt::format("--set {}: expected an index after {}", ov, parts[i - 1]));
            }
            if (i + 1 >= parts.size() || idx >= arr.size() || !arr.get(idx)->is_table())
                throw SceneError(fmt::format("--set {}: no such table", ov));
            t = arr.get(idx)->as_table();
        } else {
            if (!n) n = t->insert(parts[i], toml::table{}).first->second.as_table();
            if (!n->is_table()) throw SceneError(fmt::format("--set {}: {} is not a table", ov, parts[i]));
            t = n->as_table();
        }
    }
    t->insert_or_assign(parts.back(), *value_table.get("v"));
}

Scene parse(const toml::table& root, const std::string& path) {
    Scene s;
    s.path = path;
    for (auto&& [k, v] : root) {
        bool known = false;
        for (const auto& key : key_table) known = known || key.table == k.str();
        if (!known) s.fail(line_of(v), std::string(k.str()), "unknown table or key");
    }
    auto table = [&](const char* name) -> const toml::table* {
        const toml::node* n = root.get(name);
        if (!n) return nullptr;
        if (!n->is_table()) s.fail(line_of(*n), name, "expected a table [" + std::string(name) + "]");
        return n->as_table();
    };
    auto array_of_tables = [&](const char* name) {
        std::vector<const toml::table*> out;
        const toml::node* n = root.get(name);
        if (!n) return out;
        const toml::array* a = n->as_array();
        if (!a || !a->is_array_of_tables()) s.fail(line_of(*n), name, "expected [[" + std::string(name) + "]] tables");
        for (const auto& e : *a) out.push_back(e.as_table());
        return out;
    };

    const toml::table* sim_t = table("simulation");
    if (!sim_t) s.fail(1, "simulation", "missing [simulation] table");
    {
        Reader r(s, *sim_t, "simulation", "simulation");
        auto& sim = s.simulation;
        const long dim = r.integer("dimension");
        if (dim != 2 && dim != 3) r.fail("dimension", fmt::format("must be 2 or 3 (got {})", dim));
        sim.dimension = static_cast<int>(dim);
        sim.duration = r.positive("duration");
        sim.time_step = r.non_negative("time_step", 0.0);
        sim.line_time_step = r.line("time_step");
        sim.line = r.line(), sim.line_duration = r.line("duration"), sim.line_steps_per_contact = r.line("steps_per_contact");
        sim.steps_per_contact = r.positive("steps_per_contact", 50.0);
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
    const int dim = s.simulation.dimension;

    if (const toml::table* out_t = table("output")) {
        Reader r(s, *out_t, "output", "output");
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
        if (r.has("outlet_height")) s.output.outlet_height = r.number("outlet_height");
        if (const toml::node* n = r.node("snapshots")) {
            const toml::array* a = n->as_array();
            if (!a) r.fail("snapshots", "expected an array of times [s]");
            for (const auto& e : *a) {
                if (!e.is_number()) r.fail("snapshots", "times must be numbers");
                const double t = as_double(e);
                if (!(t >= 0.0) || !std::isfinite(t)) r.fail("snapshots", fmt::format("times must be >= 0 (got {})", t));
                s.output.snapshots.push_back(t);
            }
        }
        r.finish();
    }

    const auto mats = array_of_tables("material");
    if (mats.empty()) s.fail(1, "material", "at least one [[material]] is required");
    for (std::size_t i = 0; i < mats.size(); ++i) {
        Reader r(s, *mats[i], "material", fmt::format("material[{}]", i));
        MaterialSpec m;
        m.line = r.line();
        m.name = r.string("name");
        for (const auto& o : s.materials)
            if (o.name == m.name) r.fail("name", fmt::format("duplicate material name \"{}\"", m.name));
        m.density = r.positive("density");
        m.contact = r.choice("contact", {"linear", "hertz"}, "linear") == "linear" ? NormalLawKind::linear
                                                                                   : NormalLawKind::hertz;
        if (m.contact == NormalLawKind::linear) {
            m.stiffness = r.positive("stiffness");
            for (const char* k : {"youngs_modulus", "poisson_ratio"})
                if (r.has(k)) r.fail(k, "not used by contact = \"linear\" (give stiffness)");
        } else {
            m.youngs_modulus = r.positive("youngs_modulus");
            m.poisson_ratio = r.number("poisson_ratio", 0.3);
            if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
                r.fail("poisson_ratio", fmt::format("must be in (-1, 0.5) (got {})", m.poisson_ratio));
            if (r.has("stiffness")) r.fail("stiffness", "not used by contact = \"hertz\" (give youngs_modulus)");
        }
        m.restitution = r.number("restitution");
        if (!(m.restitution > 0.0 && m.restitution <= 1.0))
            r.fail("restitution", fmt::format("must be in (0, 1] (got {})", m.restitution));
        m.friction = r.non_negative("friction", 0.0);
        const std::string dm = r.choice("damping_mass", {"contact", "body", "isolated"}, "contact");
        m.damping_mass = dm == "contact" ? DampingMassKind::contact
                         : dm == "body"  ? DampingMassKind::body
                                         : DampingMassKind::isolated;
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
    auto material_index = [&](Reader& r) {
        const std::string name = r.string("material");
        for (std::size_t i = 0; i < s.materials.size(); ++i)
            if (s.materials[i].name == name) return static_cast<int>(i);
        r.fail("material", fmt::format("no [[material]] named \"{}\"", name));
    };

    // Geometry and material of a rod: shared by [[rod]] and [[source]].
    auto read_rod_shape = [&](Reader& r, RodSpec& rod) {
        rod.material = material_index(r);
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
    };

    const auto rods = array_of_tables("rod");
    for (std::size_t i = 0; i < rods.size(); ++i) {
        Reader r(s, *rods[i], "rod", fmt::format("rod[{}]", i));
        RodSpec rod;
        rod.line = r.line();
        read_rod_shape(r, rod);
        rod.position = r.vector("position", dim);
        rod.axis = r.vector("axis", dim, dim == 3 ? Vec3{0, 0, 1} : Vec3{1, 0, 0});
        if (norm(rod.axis) == 0.0) r.fail("axis", "must not be the zero vector");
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

    const auto sources = array_of_tables("source");
    for (std::size_t i = 0; i < sources.size(); ++i) {
        Reader r(s, *sources[i], "source", fmt::format("source[{}]", i));
        SourceSpec src;
        src.line = r.line();
        src.rod.line = src.line;
        read_rod_shape(r, src.rod);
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

    const auto walls = array_of_tables("wall");
    for (std::size_t i = 0; i < walls.size(); ++i) {
        Reader r(s, *walls[i], "wall", fmt::format("wall[{}]", i));
        WallSpec w;
        w.line = r.line();
        const std::string type = r.choice("type", {"plane", "polygon", "segment"});
        w.material = material_index(r);
        if (r.has("remove_at")) w.remove_at = r.non_negative("remove_at");
        if (type == "plane") {
            w.type = WallKind::plane;
            w.point = r.vector("point", dim);
            w.normal = r.vector("normal", dim);
            if (norm(w.normal) == 0.0) r.fail("normal", "must not be the zero vector");
        } else {
            w.type = type == "polygon" ? WallKind::polygon : WallKind::segment;
            if (type == "polygon" && dim != 3) r.fail("type", "polygon walls are for dimension = 3 (use segment)");
            if (type == "segment" && dim != 2) r.fail("type", "segment walls are for dimension = 2 (use polygon)");
            const toml::node* vn = r.node("vertices");
            if (!vn) r.fail("vertices", "missing (required)");
            const toml::array* va = vn->as_array();
            if (!va) r.fail("vertices", "expected an array of points");
            for (const auto& e : *va) w.vertices.push_back(r.as_vector(e, r.key("vertices"), dim));
            if (type == "segment") {
                if (w.vertices.size() != 2) r.fail("vertices", "a segment has exactly 2 vertices");
                if (norm(sub(w.vertices[1], w.vertices[0])) == 0.0) r.fail("vertices", "degenerate segment (zero length)");
            } else {
                const std::size_t nv = w.vertices.size();
                if (nv < 3) r.fail("vertices", "a polygon needs at least 3 vertices");
                Vec3 nrm{0, 0, 0};
                for (std::size_t k = 0; k < nv; ++k) {
                    const Vec3 c = cross(w.vertices[k], w.vertices[(k + 1) % nv]);
                    for (int a = 0; a < 3; ++a) nrm[a] += c[a];
                }
                const double area2 = norm(nrm);
                double size = 0.0;
                for (const auto& v : w.vertices) size = std::max(size, norm(sub(v, w.vertices[0])));
                if (area2 <= 1e-12 * size * size) r.fail("vertices", "degenerate polygon (zero area)");
                for (auto& c : nrm) c /= area2;
                for (std::size_t k = 0; k < nv; ++k) {
                    if (std::abs(dot(sub(w.vertices[k], w.vertices[0]), nrm)) > 1e-9 * size)
                        r.fail("vertices", fmt::format("vertex {} is not in the polygon's plane", k));
                    const Vec3 e1 = sub(w.vertices[(k + 1) % nv], w.vertices[k]);
                    const Vec3 e2 = sub(w.vertices[(k + 2) % nv], w.vertices[(k + 1) % nv]);
                    if (dot(cross(e1, e2), nrm) < -1e-12 * size * size)
                        r.fail("vertices", "polygon is not convex (or its vertices are out of order)");
                }
            }
        }
        r.finish();
        s.walls.push_back(w);
    }
    if (s.rods.empty() && s.sources.empty()) s.fail(1, "rod", "the scene has no [[rod]] and no [[source]]");
    if (std::isinf(s.output.outlet_height)) s.output.outlet_height = s.simulation.sink;
    check_box(s);

    // --scale: more rods, same shapes. Lengths of the container grow by scale^(1/dim) about the
    // origin (put the outlet there), so the fill height stays alike.
    if (s.simulation.scale != 1.0) {
        const double f = std::pow(s.simulation.scale, 1.0 / dim);
        auto stretch = [&](Vec3& v) { for (auto& c : v) c *= f; };
        for (auto& w : s.walls) {
            stretch(w.point);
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
    for (const auto& src : s.sources) {
        RodSpec rod = src.rod;
        for (int a = 0; a < 3; ++a) rod.position[a] = 0.5 * (src.region_min[a] + src.region_max[a]);
        rod.axis = src.axis;
        s.expected_rods.push_back(rod);
    }
    return s;
}

Scene load(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
    toml::table root;
    try {
        root = toml::parse(text, path);
    } catch (const toml::parse_error& e) {
        throw SceneError(fmt::format("{}:{}: {}", path, e.source().begin.line, e.description()));
    }
    for (const auto& ov : overrides) apply_override(root, ov);
    return parse(root, path);
}

}  // namespace

const std::vector<SceneKey>& scene_keys() { return key_table; }

bool is_scene_key(std::string_view table, std::string_view name) { return listed(table, name); }

std::string scene_keys_markdown() {
    struct Section {
        std::string_view table, heading, text;
    };
    static constexpr Section sections[] = {
        {"simulation", "`[simulation]`", "Required, once."},
        {"output", "`[output]`", "Optional, once. The files each key turns on: [README.md, Outputs](../README.md#outputs)."},
        {"material", "`[[material]]`", "One or more. A contact between two materials uses the harmonic mean of "
                                       "their stiffnesses, 2 / (1/k_a + 1/k_b) (Hertz: 1/E* = (1 - nu_a^2)/E_a + "
                                       "(1 - nu_b^2)/E_b), and geometric means for e and mu."},
        {"rod", "`[[rod]]`", "Zero or more bodies present from the start."},
        {"source", "`[[source]]`", "Zero or more: each pours rods of one shape into a box during [start, stop), "
                                   "at random centres and orientations, never overlapping anything. A scene needs "
                                   "at least one `[[rod]]` or `[[source]]`."},
        {"wall", "`[[wall]]`", "Zero or more."},
    };
    auto cell = [](std::string_view v) {
        std::string o;
        for (char c : v) {
            if (c == '|') o += '\\';
            o += c;
        }
        return o;
    };
    std::string o =
        "# Scene keys\n\n"
        "<!-- Generated by `rodem keys --markdown` from the loader's key table (src/scene_toml.cpp). Do not edit:\n"
        "     regenerate with `build/rodem keys --markdown > docs/scenes.md`; the test unit.scene_keys fails when the\n"
        "     two differ. -->\n\n"
        "A scene is a TOML file (examples in `data/`). Units are SI. A vector has `dimension` components\n"
        "(`[x, y]` in 2D, `[x, y, z]` in 3D). The loader knows exactly the keys below: any other key, a wrong\n"
        "type, a value out of range or a missing required key stops `rodem run` and `rodem check` before\n"
        "anything is written, with one line `file:line: key: problem` and exit code 2.\n\n"
        "`rodem run SCENE --set KEY=VALUE` replaces or adds a key before validation; VALUE is TOML and an\n"
        "array of tables is indexed from 0: `--set simulation.duration=0.1`, `--set material.0.friction=0.3`,\n"
        "`--set rod.0.velocity=[0, 0, -2]`.\n";
    std::size_t rows = 0;
    for (const Section& sec : sections) {
        o += fmt::format("\n## {}\n\n{}\n\n| key | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n",
                         sec.heading, sec.text);
        for (const auto& k : key_table)
            if (k.table == sec.table) {
                o += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.name, cell(k.type), cell(k.unit), cell(k.range),
                                 cell(k.fallback), cell(k.meaning));
                ++rows;
            }
    }
    if (rows != key_table.size()) throw std::logic_error("scene_keys_markdown: a table of the key table has no section");
    return o;
}

Scene load_scene_from_string(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides) {
    return load(text, path, overrides);
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st))
        throw SceneError(fmt::format("{}: cannot open the scene file: {}", path, ec ? ec.message() : "no such file"));
    if (!std::filesystem::is_regular_file(st)) throw SceneError(fmt::format("{}: not a regular file", path));
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > scene_max_bytes)
        throw SceneError(fmt::format("{}: {} bytes: larger than a scene may be ({} MiB)", path, size, scene_max_bytes >> 20));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError(fmt::format("{}: cannot open the scene file", path));
    std::string text(static_cast<std::size_t>(ec ? 0 : size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (static_cast<std::size_t>(in.gcount()) != text.size() || in.peek() != std::char_traits<char>::eof())
        throw SceneError(fmt::format("{}: cannot read the scene file (it changed while read)", path));
    return load(text, path, overrides);
}

std::string override_message(const std::string& message, const std::string& path,
                             const std::vector<std::string>& overrides) {
    const std::string no_line = path + ":0: ";
    if (message.compare(0, no_line.size(), no_line) != 0) return message;
    const std::string rest = message.substr(no_line.size());
    const std::string key = rest.substr(0, rest.find(": "));
    for (const auto& ov : overrides) {
        // material.0.friction is material[0].friction in messages
        std::string k = ov.substr(0, ov.find('='));
        std::string named;
        std::stringstream ss(k);
        for (std::string part; std::getline(ss, part, '.');)
            named += !part.empty() && std::all_of(part.begin(), part.end(), ::isdigit) ? "[" + part + "]"
                                                                                       : (named.empty() ? "" : ".") + part;
        if (key == named || key.rfind(named + ".", 0) == 0 || named.rfind(key + ".", 0) == 0)
            return "--set " + ov + ": " + rest;
    }
    return message;
}

}  // namespace rodem
