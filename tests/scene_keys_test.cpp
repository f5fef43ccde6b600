// SPDX-License-Identifier: MIT
// The scene-key table is the one source of truth: docs/scenes.md is generated from it, every key
// it lists is accepted by the loader, and the loader rejects every key it does not list.
#include <boost/test/unit_test.hpp>
#include <fmt/format.h>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "helpers.hpp"
#include "rodem/contact/normal_laws.hpp"
#include "rodem/run/restart.hpp"

using namespace rodem;
using rodem::test::slurp;

namespace {

// Between them, these scenes hold every key of the table (the test checks that they do).
const std::string scene_3d = R"([simulation]
dimension = 3
duration = 1e-3
time_step = 0
steps_per_contact = 40
start_overlap = 0.03
gravity = [0, 0, -9.81]
skin = 1e-4
skin_growth = 4
impact_velocity = 1.0
sink = -0.05
scale = 1.0

[output]
directory = "out/keys"
every = 10
vtk_every = 1e-4
checkpoint_every = 5e-4
stats_every = 1e-4
outlet_height = -0.01
snapshots = [0.0, 5e-4]
wall_forces_every = 10
contact_forces = true

[[material]]
name = "glass"
density = 2500.0
contact = "linear"
stiffness = 2.0e5
restitution = 0.8
friction = 0.3
damping_mass = "contact"
tangential_stiffness_ratio = 0.3
tangential_damping_ratio = 0.1

[[rod]]
material = "glass"
model = "superposed"
diameter = 1e-3
spheres = 5
spacing = 0.5e-3
mass_properties = "union"
position = [0, 0, 0.01]
axis = [1, 0, 1]
velocity = [0, 0, -1]
angular_velocity = [0, 1, 0]
fixed = false

[[source]]
material = "glass"
model = "spherocylinder"
diameter = 1e-3
length = 3e-3
rate = 1000.0
start = 0.0
stop = 1e-3
region_min = [-0.01, -0.01, 0.02]
region_max = [0.01, 0.01, 0.03]
seed = 7
velocity = [0, 0, -0.5]
axis = [0, 0, 1]
max_angle = 45.0
gap = 1e-5
max_tries = 10

[[source]]
material = "glass"
model = "bumpy"
diameter = 1e-3
spheres = 3
spacing = 1e-3
mass_properties = "sum"
rate = 1000.0
stop = 1e-3
region_min = [-0.01, -0.01, 0.04]
region_max = [0.01, 0.01, 0.05]

[[wall]]
type = "plane"
material = "glass"
point = [0, 0, 0]
normal = [0, 0, 1]
remove_at = 1.0

[[wall]]
type = "polygon"
material = "glass"
vertices = [[-0.01, -0.01, 0.001], [0.01, -0.01, 0.001], [0.01, 0.01, 0.001], [-0.01, 0.01, 0.001]]
velocity = [0.1, 0, 0]
angular_velocity = [0, 0, 1.0]
center = [0, 0, 0.001]
oscillation_amplitude = [0, 0, 1e-4]
oscillation_frequency = 20.0

[[wall]]
type = "mesh"
material = "glass"
file = ")" RODEM_SOURCE_DIR R"(/data/drum.stl"
scale = 0.001
offset = [0, 0, 0.2]
)";

const std::string scene_2d = R"([simulation]
dimension = 2
duration = 1e-3
thickness = 1e-3
periodic = [true, true]
box_min = [-0.02, -0.02]
box_max = [0.02, 0.02]
shear_rate = 1.0
shear_offset = 1e-3
pressure = 10.0
pressure_time = 1e-3

[output]
stress_every = 5

[[material]]
name = "steel"
density = 7800.0
contact = "hertz"
youngs_modulus = 1e8
poisson_ratio = 0.3
restitution = 0.5

[[rod]]
material = "steel"
model = "spherocylinder"
diameter = 1e-3
length = 2e-3
position = [0, 0.01]
angular_velocity = 1.0

[[wall]]
type = "segment"
material = "steel"
vertices = [[-0.01, 0], [0.01, 0]]
)";

using KeySet = std::set<std::pair<std::string, std::string>>;

/// (table, key) of every key written in a scene text.
KeySet keys_in(const std::string& text) {
    KeySet out;
    const toml::table root = toml::parse(text);
    for (auto&& [t, node] : root) {
        const std::string table(t.str());
        auto add = [&](const toml::table& tab) {
            for (auto&& [k, v] : tab) out.emplace(table, std::string(k.str()));
        };
        if (const toml::table* tab = node.as_table()) add(*tab);
        if (const toml::array* arr = node.as_array())
            for (const auto& e : *arr) add(*e.as_table());
    }
    return out;
}

KeySet table_keys() {
    KeySet out;
    for (const auto& k : rodem::scene_keys()) out.emplace(std::string(k.table), std::string(k.name));
    return out;
}

std::string error_of(const std::string& text, const std::vector<std::string>& overrides) {
    try {
        load_scene_from_string(text, "keys.toml", overrides);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(scene_keys)

BOOST_AUTO_TEST_CASE(table_is_well_formed) {
    std::map<std::pair<std::string, std::string>, int> seen;
    for (const auto& k : rodem::scene_keys()) {
        BOOST_TEST_CONTEXT(k.table << "." << k.name) {
            const int times = ++seen[std::make_pair(std::string(k.table), std::string(k.name))];
            BOOST_TEST(times == 1);
            BOOST_TEST(!k.type.empty());
            BOOST_TEST(!k.fallback.empty());
            BOOST_TEST(!k.meaning.empty());
            BOOST_TEST(is_scene_key(k.table, k.name));
        }
    }
    BOOST_TEST(!is_scene_key("simulation", "no_such_key"));
}

BOOST_AUTO_TEST_CASE(docs_page_is_generated_from_the_table) {
    const std::string expected = scene_keys_markdown();
    const std::string actual = slurp(std::string(RODEM_SOURCE_DIR) + "/docs/scenes.md");
    if (actual != expected) {
        std::istringstream a(actual), e(expected);
        std::string la, le;
        int line = 0;
        while (true) {
            ++line;
            const bool ga = static_cast<bool>(std::getline(a, la)), ge = static_cast<bool>(std::getline(e, le));
            if (!ga && !ge) break;
            if (la != le || ga != ge) {
                BOOST_ERROR("docs/scenes.md differs from the key table at line "
                            << line << " (regenerate: build/rodem keys --markdown > docs/scenes.md)\n  docs:  " << la
                            << "\n  table: " << le);
                break;
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(command_line_prints_the_docs_page) {
    std::unique_ptr<FILE, int (*)(FILE*)> p(popen(RODEM_EXE " keys --markdown", "r"), pclose);
    BOOST_REQUIRE(p);
    std::string out;
    char buf[4096];
    for (std::size_t n; (n = fread(buf, 1, sizeof buf, p.get())) > 0;) out.append(buf, n);
    BOOST_TEST(out == scene_keys_markdown());
}

BOOST_AUTO_TEST_CASE(every_listed_key_is_accepted) {
    // (a pressure control of every box length: only without shear, so not in the 2D scene)
    const std::string scene_box = R"([simulation]
dimension = 3
duration = 1e-3
periodic = [true, true, true]
box_min = [0, 0, 0]
box_max = [1e-2, 1e-2, 1e-2]
pressure = 10.0
pressure_axes = "each"
[[material]]
name = "m"
density = 2500.0
stiffness = 2.0e5
restitution = 0.5
[[rod]]
material = "m"
model = "sphere"
diameter = 1e-3
position = [5e-3, 5e-3, 5e-3]
)";
    BOOST_REQUIRE_NO_THROW(load_scene_from_string(scene_3d, "keys_3d.toml"));
    BOOST_REQUIRE_NO_THROW(load_scene_from_string(scene_2d, "keys_2d.toml"));
    BOOST_REQUIRE_NO_THROW(load_scene_from_string(scene_box, "keys_box.toml"));
    KeySet used = keys_in(scene_3d);
    for (const auto& k : keys_in(scene_2d)) used.insert(k);
    for (const auto& k : keys_in(scene_box)) used.insert(k);
    const KeySet listed = table_keys();
    for (const auto& k : listed)
        BOOST_TEST(used.count(k) == 1u, "the test scenes do not use " << k.first << "." << k.second);
    for (const auto& k : used)
        BOOST_TEST(listed.count(k) == 1u, "accepted but not in the key table: " << k.first << "." << k.second);
}

BOOST_AUTO_TEST_CASE(every_unlisted_key_is_rejected) {
    // Every key name of every table, tried in each table that does not list it.
    std::set<std::string> names{"bogus", "Dimension", "rod"};
    std::set<std::string> tables;
    for (const auto& k : rodem::scene_keys()) names.emplace(k.name), tables.emplace(k.table);
    for (const std::string& table : tables) {
        const bool array = table != "simulation" && table != "output";
        for (const std::string& name : names) {
            if (is_scene_key(table, name)) continue;
            const std::string path = array ? table + ".0." + name : table + "." + name;
            const std::string shown = array ? table + "[0]." + name : table + "." + name;
            const std::string err = error_of(scene_3d, {path + "=1"});
            BOOST_TEST(err.find(": " + shown + ": ") != std::string::npos, path << " accepted or not named: " << err);
        }
    }
    BOOST_TEST(error_of(scene_3d + "\n[bogus]\nx = 1\n", {}).find("bogus: unknown table or key") != std::string::npos);
}

// A normal law declares its own material keys: the key table lists each (as the law's), the
// loader reads them for that law only, and a checkpoint's fixed scene holds every one.
BOOST_AUTO_TEST_CASE(each_law_declares_its_keys) {
    const std::string base = "[simulation]\ndimension = 3\nduration = 1e-3\n[[material]]\nname = \"m\"\n"
                             "density = 1000.0\nrestitution = 0.5\n";
    // (A scene needs a body: one sphere, after the material's keys.)
    const std::string rod = "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = [0, 0, 0.01]\n";
    NormalLaws::each([&](auto law) {
        using Law = typename decltype(law)::type;
        std::string own;
        for (const LawParam& p : Law::params) {
            BOOST_TEST_CONTEXT(Law::keyword << " " << p.key) {
                BOOST_TEST(is_scene_key("material", p.key));
                for (const auto& k : rodem::scene_keys())
                    if (k.table == "material" && k.name == p.key)
                        BOOST_TEST(k.meaning.find(std::string("(") + Law::keyword + " only)") != std::string_view::npos);
            }
            if (p.is_required()) own += fmt::format("{} = 2.0\n", p.key);
        }
        const Scene s = load_scene_from_string(base + fmt::format("contact = \"{}\"\n", Law::keyword) + own + rod, "law.toml");
        BOOST_TEST(s.materials.front().contact == Law::keyword);
        const std::string fixed = fixed_scene_text(s, 0.0);
        NormalLaws::each([&](auto other) {
            for (const LawParam& p : decltype(other)::type::params) {
                BOOST_TEST(fixed.find(fmt::format("material[0].{} = ", p.key)) != std::string::npos);
                const bool foreign = std::string_view(decltype(other)::type::keyword) != Law::keyword;
                if (foreign && p.is_required())  // another law's key is refused at its line
                    BOOST_CHECK_THROW(load_scene_from_string(base + fmt::format("contact = \"{}\"\n", Law::keyword) + own +
                                                          fmt::format("{} = 3.0\n", p.key) + rod,
                                                      "law.toml"),
                                      SceneError);
            }
        });
    });
    BOOST_CHECK_THROW(load_scene_from_string(base + "contact = \"nonesuch\"\n" + rod, "law.toml"), SceneError);
}

BOOST_AUTO_TEST_SUITE_END()
