// SPDX-License-Identifier: MIT
// Scene errors: each bad input gives `file:line: key: problem` (docs/scenes.md).
#include <boost/test/unit_test.hpp>
#include <string>
#include <utility>
#include <vector>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
const std::string good_3d = R"([simulation]
dimension = 3
duration = 1e-4
gravity = [0, 0, -9.81]

[[material]]
name = "glass"
density = 2500.0
stiffness = 2.0e5
restitution = 0.8

[[rod]]
material = "glass"
diameter = 1e-3
spheres = 21
spacing = 0.5e-3
position = [0, 0, 0.01]
axis = [1, 0, 1]

[[wall]]
type = "plane"
material = "glass"
point = [0, 0, 0]
normal = [0, 0, 1]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto p = s.find(from);
    BOOST_REQUIRE_MESSAGE(p != std::string::npos, "fixture lacks " << from);
    return s.replace(p, from.size(), to);
}

std::string error_of(const std::string& text) {
    try {
        Solver<3> s(load_scene_from_string(text, "bad.toml"));
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

BOOST_AUTO_TEST_SUITE(scene_toml)

BOOST_AUTO_TEST_CASE(good_scene_loads) {
    const Scene s = load_scene_from_string(good_3d, "good.toml");
    BOOST_TEST(s.rods.size() == 1u);
    BOOST_TEST(s.rods[0].spheres == 21);
    BOOST_TEST(error_of(good_3d) == "");
}

BOOST_AUTO_TEST_CASE(integers_beyond_double_precision_are_numbers) {
    // 2^53 + 1 has no exact double: toml++ converts it to none; the loader rounds it (found by
    // the fuzzer as an uncaught bad_optional_access).
    const std::string big = "9007199254740993";
    const Scene s = load_scene_from_string(simulation(3, 1.0, "time_step = 1e-5\ngravity = [0, 0, " + big + "]") +
                                               material() + "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 3\nspacing = 5e-4\nposition = [0.0, 0.0, 1e-3]\n" + floor_wall(3),
                                           "big.toml");
    BOOST_TEST(s.simulation.gravity[2] == 9007199254740992.0);
    BOOST_CHECK_THROW(load_scene_from_string("[simulation]\ndimension = 3\nduration = -" + big + "\n", "big.toml"),
                      SceneError);
}

BOOST_AUTO_TEST_CASE(each_bad_input_names_file_line_key) {
    struct Case {
        std::string from, to, expect;
    };
    const std::vector<Case> cases{
        {"density = 2500.0", "density = -2500.0", "bad.toml:8: material[0].density: must be > 0"},
        {"density = 2500.0", "density = \"heavy\"", "bad.toml:8: material[0].density: expected a number"},
        {"spacing = 0.5e-3", "spacing = 2e-3", "bad.toml:16: rod[0].spacing: s = 0.002 > d = 0.001"},
        {"spheres = 21", "spheres = 0", "bad.toml:15: rod[0].spheres: must be >= 1"},
        {"spheres = 21", "spheres = 2.5", "bad.toml:15: rod[0].spheres: expected an integer"},
        {"restitution = 0.8", "restitution = 1.3", "bad.toml:10: material[0].restitution: must be in (0, 1]"},
        {"restitution = 0.8", "restitution = 0.0", "bad.toml:10: material[0].restitution: must be in (0, 1]"},
        {"axis = [1, 0, 1]", "axis = [0, 0, 0]", "bad.toml:18: rod[0].axis: must not be the zero vector"},
        {"axis = [1, 0, 1]", "axis = [1, 0]", "bad.toml:18: rod[0].axis: expected 3 components"},
        {"material = \"glass\"\ndiameter", "material = \"sand\"\ndiameter", "bad.toml:13: rod[0].material: no [[material]] named \"sand\""},
        {"stiffness = 2.0e5", "stiffness = 2.0e5\ncolour = 1", "bad.toml:10: material[0].colour: unknown key"},
        {"stiffness = 2.0e5", "", "bad.toml:6: material[0].stiffness: missing (required)"},
        {"normal = [0, 0, 1]", "normal = [0, 0, 0]", "bad.toml:24: wall[0].normal: must not be the zero vector"},
        {"type = \"plane\"", "type = \"sphere\"", "bad.toml:21: wall[0].type: \"sphere\" is not one of"},
        {"dimension = 3", "dimension = 4", "bad.toml:2: simulation.dimension: must be 2 or 3"},
        {"duration = 1e-4", "duration = 1e-4\ntime_step = 1e-3", "bad.toml:4: simulation.time_step: 0.001 s exceeds the stability limit"},
        {"duration = 1e-4", "duration = 1e-4\nthickness = 1e-3", "bad.toml:4: simulation.thickness: only for dimension = 2"},
        {"duration = 1e-4", "duration = 1e-4\nskin_growth = 0.5", "bad.toml:4: simulation.skin_growth: must be >= 1"},
        {"gravity = [0, 0, -9.81]", "gravity = [0, -9.81]", "bad.toml:4: simulation.gravity: expected 3 components"},
        {"[[wall]]", "[[walls]]", "bad.toml:20: walls: unknown table or key"},
        {"[[rod]]", "[[material]]\nname = \"glass\"\ndensity = 1.0\nstiffness = 1.0\nrestitution = 0.5\n[[rod]]",
         "bad.toml:13: material[1].name: duplicate material name \"glass\""},
        {"duration = 1e-4", "duration = 1e-4 1", "bad.toml:3: "},
    };
    for (const auto& c : cases) {
        const std::string msg = error_of(replace(good_3d, c.from, c.to));
        BOOST_TEST_CONTEXT("case " << c.to) {
            BOOST_TEST(msg.rfind(c.expect, 0) == 0u, "got: " << msg << "\nexpected prefix: " << c.expect);
            BOOST_TEST(msg.find('\n') == std::string::npos);  // one line
        }
    }
}

BOOST_AUTO_TEST_CASE(polygon_walls_are_checked) {
    const std::string plane = "type = \"plane\"\nmaterial = \"glass\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]";
    auto poly = [&](const std::string& v) {
        return replace(good_3d, plane, "type = \"polygon\"\nmaterial = \"glass\"\nvertices = " + v);
    };
    BOOST_TEST(error_of(poly("[[0,0,0],[1,0,0],[1,1,0],[0,1,0]]")) == "");
    BOOST_TEST(error_of(poly("[[0,0,0],[1,0,0],[2,0,0]]")).find("degenerate polygon") != std::string::npos);
    BOOST_TEST(error_of(poly("[[0,0,0],[1,0,0],[1,1,0],[0,1,1]]")).find("not in the polygon's plane") != std::string::npos);
    BOOST_TEST(error_of(poly("[[0,0,0],[2,0,0],[2,2,0],[1,0.5,0]]")).find("not convex") != std::string::npos);
    BOOST_TEST(error_of(poly("[[0,0],[1,0],[1,1]]")).find("expected 3 components") != std::string::npos);
    // (the key once, at its line)
    BOOST_TEST(error_of(poly("[[0,0,nan],[1,0,0],[1,1,0]]")) == "bad.toml:23: wall[0].vertices: components must be finite",
               error_of(poly("[[0,0,nan],[1,0,0],[1,1,0]]")));
}

BOOST_AUTO_TEST_CASE(what_cannot_be_meant_names_its_key) {
    BOOST_TEST(error_of(replace(good_3d, "name = \"glass\"", "name = \"\"")) == "bad.toml:7: material[0].name: must not be empty");
    const std::string late = replace(good_3d, "[[material]]", "[output]\nsnapshots = [0.5]\n[[material]]");
    BOOST_TEST(error_of(late) == "bad.toml:7: output.snapshots: 0.5 s is beyond simulation.duration = 0.0001 s",
               error_of(late));
    // A run shortened on the command line leaves the file's later snapshots unwritten; snapshots
    // given there are checked.
    BOOST_CHECK_NO_THROW(load_scene_from_string(late, "x.toml", {"simulation.duration=2e-4"}));
    BOOST_CHECK_THROW(load_scene_from_string(good_3d, "x.toml", {"output.snapshots=[0.5]"}), SceneError);
    // A contact time out of double range names the material, not the time step.
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"density = 2500.0", "density = 1e-300"},
                                   {"stiffness = 2.0e5", "stiffness = 1e308"}}) {
        const std::string m = error_of(replace(good_3d, from, to));
        BOOST_TEST(m.find("bad.toml:6: material[0]: its contact with material[0] lasts") == 0u, m);
    }
}

BOOST_AUTO_TEST_CASE(overrides_name_their_origin) {
    auto message = [](const std::string& text, const std::vector<std::string>& ov) {
        try {
            (void)load_scene_from_string(text, "x.toml", ov);
        } catch (const SceneError& e) {
            return override_message(e.what(), "x.toml", ov);
        }
        return std::string();
    };
    BOOST_TEST(message(good_3d, {"source.0.rate=10"}) == "--set source.0.rate=10: the scene has no [[source]] tables");
    BOOST_TEST(message(good_3d, {"simulation.duration=0.002\n[foo]"}) == "--set simulation.duration: the value must be on one line");
    BOOST_TEST(message(good_3d, {"simulation.duration=0.002 [foo]"}).find("--set simulation.duration=0.002 [foo]: the value is not TOML") == 0u);
    // A value given by --set over one in the file is the override's, not the file line's.
    BOOST_TEST(message(good_3d, {"rod.0.spheres=0"}) == "--set rod.0.spheres=0: rod[0].spheres: must be >= 1 (got 0)");
    BOOST_TEST(message(good_3d, {"simulation.duration=1", "simulation.duration=-1"}).find("--set simulation.duration=-1: ") == 0u);
    // No line at all: none printed.
    BOOST_TEST(message("[output]\nevery = 1\n", {}) == "x.toml: simulation: missing [simulation] table");
}

BOOST_AUTO_TEST_CASE(overrides_replace_keys) {
    const Scene s = load_scene_from_string(good_3d, "x.toml", {"simulation.duration=0.5", "rod.0.spheres=3"});
    BOOST_TEST(s.simulation.duration == 0.5);
    BOOST_TEST(s.rods[0].spheres == 3);
}

BOOST_AUTO_TEST_SUITE_END()
