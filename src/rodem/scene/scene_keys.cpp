// SPDX-License-Identifier: MIT
// The loader's table of scene keys: the loader reads no key that is not here (scene_reader.hpp
// checks), and docs/scenes.md is generated from it (`rodem keys --markdown`).
#include <fmt/format.h>

#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string>
#include <string_view>

#include "rodem/contact/normal_laws.hpp"
#include "rodem/scene/scene_toml.hpp"

namespace rodem {
namespace {

// The keys a scene may hold: the loader accepts no other (Reader checks every key it reads
// against this table), and docs/scenes.md is generated from it. A new key goes here first.
constexpr std::string_view dim_vec = "array of dimension numbers";

/// A text the key table keeps for the program's life (its entries are views).
std::string_view kept(std::string text) {
    static std::deque<std::string> texts;
    return texts.emplace_back(std::move(text));
}

/// What the key table says of the normal laws, from their own declarations (normal_laws.hpp).
struct LawTexts {
    std::string choices;             ///< "\"linear\", \"hertz\""
    std::string tangential_default;  ///< "2/7 (linear), ..."
};
LawTexts law_texts() {
    LawTexts t;
    NormalLaws::each([&](auto law) {
        using Law = typename decltype(law)::type;
        const bool first = t.choices.empty();
        t.choices += fmt::format("{}\"{}\"", first ? "" : ", ", Law::keyword);
        t.tangential_default += fmt::format("{}{} ({})", first ? "" : ", ", Law::default_tangential_ratio_text,
                                            Law::keyword);
    });
    return t;
}

/// The [[material]] keys of the laws: `contact`, then each law's parameters.
std::vector<SceneKey> law_keys() {
    std::vector<SceneKey> k = {{"material", "contact", "string", "", kept(law_texts().choices),
                                kept(fmt::format("\"{}\"", NormalLaws::keywords().front())),
                                "Normal contact law; every material of a scene uses the same one."}};
    NormalLaws::each([&](auto law) {
        using Law = typename decltype(law)::type;
        for (const LawParam& p : Law::params) {
            const std::string range = p.hi == LawParam::unbounded ? fmt::format("> {}", p.lo)
                                                                  : fmt::format("({}, {})", p.lo, p.hi);
            const std::string def = p.is_required() ? fmt::format("required with {}", Law::keyword)
                                                    : fmt::format("{}", p.fallback);
            k.push_back({"material", p.key, "number", p.unit, kept(range), kept(def),
                         kept(fmt::format("{} ({} only).", p.doc, Law::keyword))});
        }
    });
    return k;
}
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
        {"simulation", "start_overlap", "number", "", "> 0, < 0.1", "0.02",
         "Largest overlap of two rods, or a rod and a wall, at the start, a fraction of the smaller diameter: "
         "a scene that holds a compressed or flowing state (e.g. continuing a sheared run) has its contacts' overlaps."},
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
         "periodic. The images across the vertical faces move by gamma_dot L t. Velocities are lab-frame: a rod "
         "given no `velocity` starts on the shear profile gamma_dot (z - z_mid), one given a velocity starts with "
         "exactly it (a `final_state.csv` continues as it is)."},
        {"simulation", "shear_offset", "number", "m", "", "0",
         "With `shear_rate`: x displacement of the image one box up at t = 0. A scene that continues a sheared "
         "state takes it from that run's `summary.json` (`shear_offset`, with `box_min` and `box_max`), so the "
         "contacts across the sheared faces are kept."},
        {"simulation", "pressure", "number", "Pa", "> 0", "constant volume",
         "Constant pressure by a Berendsen control, strain rate (p - pressure) / (pressure x `pressure_time`). With "
         "`shear_rate`: of the box height, the bodies' heights following affinely. Without, in a box periodic on "
         "every axis: of every box length (isotropic, or see `pressure_axes`), the centres following affinely."},
        {"simulation", "pressure_axes", "string", "", "\"isotropic\", \"each\"", "\"isotropic\"",
         "With `pressure` and no `shear_rate`: every length by the mean pressure p = tr(sigma) / dimension "
         "(isotropic), or each by its own normal stress (each)."},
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
        {"output", "snapshots", "array of numbers", "s", "each in [0, duration]", "none",
         "Times of rod snapshots (`snapshots/rods_t*.csv`); those beyond a duration shortened by `--set` are not written."},
        {"output", "wall_forces_every", "integer", "steps", ">= 0", "0 (none)",
         "Steps between rows of `wall_forces.csv` (`t,wall,fx,fy,fz,tx,ty,tz`): per wall of the scene (a mesh is one "
         "wall, numbered as in the scene), the force the bodies exert on it and its torque about its `center` [N, N m]."},
        {"output", "contact_forces", "boolean", "", "", "false",
         "Adds the contacts to each ParaView frame (`vtk/contacts_*.vtp`: one line per touching body pair, or body and "
         "wall, with its normal and tangential force), and writes `contacts.csv` (`a,b,x,y,z,nx,ny,nz,fn,ft`, body ids, "
         "b = -1 - wall for a wall) at the end."},

        {"material", "name", "string", "", "unique, not empty", "required", "Name that rods, sources and walls refer to."},
        {"material", "density", "number", "kg/m^3", "> 0", "required", "Density of the rods."},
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
        {"material", "tangential_stiffness_ratio", "number", "", "> 0", kept(law_texts().tangential_default),
         "k_t / k_n of the tangential spring."},
        {"material", "tangential_damping_ratio", "number", "", ">= 0", "0", "gamma_t / gamma_n."},
    };
    const auto density = std::find_if(k.begin(), k.end(), [](const SceneKey& e) {
        return e.table == "material" && e.name == "density";
    });
    const std::vector<SceneKey> laws = law_keys();
    k.insert(density + 1, laws.begin(), laws.end());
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
                {"rod", "velocity", dim_vec, "m/s", "", "zero (sheared box: the shear profile)",
                 "Velocity of the centre of mass, lab frame (as the outputs write it)."},
                {"rod", "angular_velocity", "3 numbers (3D), a number (2D)", "rad/s", "", "zero", "Angular velocity."},
                {"rod", "fixed", "boolean", "", "", "false", "Immobile body (fixed bodies never touch each other)."},
            });
        }
    }
    k.insert(k.end(), {
        {"source", "rate", "number", "rods/s", "> 0", "required",
         "Rods poured per second (times `simulation.scale`); (stop - start) x rate, rounded, rods in all."},
        {"source", "start", "number", "s", ">= 0, < duration", "0", "Time the pouring starts."},
        {"source", "stop", "number", "s", "> start", "required", "Time the pouring stops."},
        {"source", "region_min", dim_vec, "m", "", "required", "Lower corner of the box of the rod centres."},
        {"source", "region_max", dim_vec, "m", ">= region_min", "required", "Upper corner of that box."},
        {"source", "seed", "integer", "", ">= 0", "1", "Seed of the random centres and orientations."},
        {"source", "velocity", dim_vec, "m/s", "", "zero (sheared box: the shear profile)",
         "Velocity of each poured rod, lab frame."},
        {"source", "axis", dim_vec, "", "not zero", "[0, 0, 1] (3D), [0, 1] (2D)",
         "Preferred axis direction (see `max_angle`)."},
        {"source", "max_angle", "number", "deg", "[0, 90]", "90",
         "Largest angle of a poured rod's axis line to `axis`; 90 = isotropic."},
        {"source", "gap", "number", "m", ">= 0", "0.05 x diameter", "Clearance to everything at insertion."},
        {"source", "max_tries", "integer", "", "1 to 100000", "20",
         "Random places tried per rod and step; a rod that finds none waits for a later step, and is dropped "
         "(counted) if the source stops first."},

        {"wall", "type", "string", "", "\"plane\", \"polygon\", \"segment\", \"mesh\"", "required",
         "plane: infinite plane (3D) or line (2D), pushing towards `normal`; polygon: finite convex polygon (3D); "
         "segment: finite segment (2D); mesh: the triangles of a mesh file (3D), acting from both sides."},
        {"wall", "material", "string", "", "a material's name", "required", "Material of the wall."},
        {"wall", "remove_at", "number", "s", ">= 0", "never", "The wall stops acting at t >= remove_at (an outlet that opens)."},
        {"wall", "point", dim_vec, "m", "", "required for plane", "A point of the plane (plane only)."},
        {"wall", "normal", dim_vec, "", "not zero", "required for plane", "Normal, towards the bodies (plane only)."},
        {"wall", "vertices", "array of points", "m", "polygon: >= 3, planar, convex, in order; segment: 2, distinct",
         "required for polygon and segment", "Corners (polygon, segment only)."},
        {"wall", "file", "string", "", "an STL (ASCII or binary) or OBJ file", "required for mesh",
         "Mesh file, relative to the scene file's folder (mesh only). Vertices at equal coordinates are joined; a "
         "missing, unreadable or empty file, a degenerate triangle, or a mesh outside 1 um to 10 km across is refused."},
        {"wall", "scale", "number", "", "> 0", "1", "Factor on the mesh file's coordinates (0.001: a CAD file in mm)."},
        {"wall", "offset", "array of 3 numbers", "m", "", "zero", "Added to the scaled mesh coordinates."},
        {"wall", "velocity", dim_vec, "m/s", "", "zero",
         "Translation velocity of the wall (any type). A plane moving in its own plane is a conveyor belt: the wall's "
         "surface velocity at the contact enters the damping and the friction. Moving walls are prescribed: the bodies "
         "never move them."},
        {"wall", "angular_velocity", "number (2D), array of 3 numbers (3D)", "rad/s", "", "zero",
         "Rotation of the wall about `center` (3D: the axis through it times the rate). The pose at time t is computed "
         "from t (nothing accumulates; a restart continues it bit for bit)."},
        {"wall", "center", dim_vec, "m", "", "the origin",
         "The point the wall turns about at t = 0 (carried along by the translation); also the point of the torque in "
         "`wall_forces.csv`."},
        {"wall", "oscillation_amplitude", dim_vec, "m", "", "none",
         "Amplitude A of a sinusoidal oscillation A sin(2 pi f t) added to the translation (a vibrated bed)."},
        {"wall", "oscillation_frequency", "number", "Hz", ">= 0", "none", "Its frequency f (with the amplitude)."},
    });
    return k;
}();

}  // namespace

const std::vector<SceneKey>& scene_keys() { return key_table; }

bool is_scene_key(std::string_view table, std::string_view name) {
    for (const auto& k : key_table)
        if (k.table == table && k.name == name) return true;
    return false;
}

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
        "<!-- Generated by `rodem keys --markdown` from the loader's key table (src/rodem/scene/scene_keys.cpp). Do not edit:\n"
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

}  // namespace rodem
