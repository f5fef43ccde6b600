// SPDX-License-Identifier: MIT
// What run refuses before step 1, and check with it: overlaps at the start naming both bodies,
// a scene beyond the neighbour grid, more steps, bodies or output than the limits unless
// forced. And the guard: valid physics (a rod sliding off a fixed rod and falling freely) runs,
// an unstable run stops.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>

#include "helpers.hpp"
#include "rodem/run/run.hpp"

using namespace rodem;
using namespace rodem::test;
namespace fs = std::filesystem;

namespace {

std::string rod(const std::string& position, const std::string& extra = "") {
    return "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " + position +
           "\naxis = [1.0, 0.0, 0.0]\n" + extra;
}

/// The message check() refuses `text` with, or "" when it accepts it.
std::string refusal(const std::string& text, bool force = false) {
    try {
        RunOptions o;
        o.force = force;
        (void)check(load_scene_from_string(text, "c.toml"), o);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(run_checks)

BOOST_AUTO_TEST_CASE(check_prints_the_plan) {
    const std::string plan = check(load_scene_from_string(simulation(3, 0.01) + material() + rod("[0, 0, 0.6e-3]") +
                                                              floor_wall(3),
                                                          "c.toml"),
                                   {});
    for (const char* w : {"time step", "stability limit", "steps to t", "bodies (", "spheres", "estimated output"})
        BOOST_TEST(plan.find(w) != std::string::npos, w);
}

BOOST_AUTO_TEST_CASE(overlaps_at_the_start_name_both_bodies) {
    const std::string two = simulation(3, 0.01) + material() + rod("[0, 0, 2e-3]") + rod("[0.5e-3, 0, 2.5e-3]");
    const std::string m = refusal(two);
    BOOST_TEST(m.find("c.toml:") == 0u);
    BOOST_TEST(m.find("rod[0].position: overlaps rod[1]") != std::string::npos, m);
    const std::string wall = simulation(3, 0.01) + material() + rod("[0, 0, 0.2e-3]") + floor_wall(3);
    BOOST_TEST(refusal(wall).find("overlaps wall[0]") != std::string::npos, refusal(wall));
    // Touching is not overlapping.
    BOOST_TEST(refusal(simulation(3, 0.01) + material() + rod("[0, 0, 0.5e-3]") + floor_wall(3)).empty());
    // 0.03 d into the floor: refused at the default tolerance, accepted with start_overlap = 0.05.
    const std::string pressed = material() + rod("[0, 0, 0.47e-3]") + floor_wall(3);
    BOOST_TEST(refusal(simulation(3, 0.01) + pressed).find("by 0.03 of its diameter at the start (tolerance 0.02)") !=
               std::string::npos, refusal(simulation(3, 0.01) + pressed));
    BOOST_TEST(refusal(simulation(3, 0.01, "start_overlap = 0.05") + pressed).empty());
    BOOST_TEST(refusal(simulation(3, 0.01, "start_overlap = 0.1") + pressed).find("c.toml:4: simulation.start_overlap: must be < 0.1") == 0u,
               refusal(simulation(3, 0.01, "start_overlap = 0.1") + pressed));
}

BOOST_AUTO_TEST_CASE(limits_refuse_unless_forced) {
    const std::string far = simulation(3, 0.01) + material() + rod("[0, 0, 0.6e-3]") + rod("[1e4, 1e4, 1e4]") + floor_wall(3);
    BOOST_TEST(refusal(far).find("rod[1].position: the bodies span") != std::string::npos, refusal(far));
    const std::string long_run = simulation(3, 1e6, "time_step = 1e-9") + material() + rod("[0, 0, 0.6e-3]");
    BOOST_TEST(refusal(long_run).find("simulation.duration") != std::string::npos, refusal(long_run));
    BOOST_TEST(refusal(long_run, true).empty());
    const std::string output = simulation(3, 100.0, "time_step = 1e-6") + "[output]\nevery = 1\n" + material() +
                               rod("[0, 0, 0.6e-3]");
    BOOST_TEST(refusal(output).find("output.every") != std::string::npos, refusal(output));
    const std::string pour = simulation(3, 0.01) + material() +
                             "[[source]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nrate = 1e12\nstop = 0.01\n"
                             "region_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n";
    BOOST_TEST(refusal(pour).find("source[0].rate") != std::string::npos, refusal(pour));
    BOOST_CHECK_EXCEPTION(load_scene_from_string(pour, "c.toml", {"simulation.scale=1e-15"}), SceneError,
                          [](const SceneError& e) { return std::string(e.what()).find("no rod to pour") != std::string::npos; });
    const std::string unstable = simulation(3, 0.01, "time_step = 1e-3") + material() + rod("[0, 0, 0.6e-3]") + floor_wall(3);
    BOOST_TEST(refusal(unstable).find("simulation.time_step") != std::string::npos, refusal(unstable));
}

BOOST_AUTO_TEST_CASE(rod_sliding_off_a_fixed_rod_runs) {
    // A soft contact (k = 20 N/m) keeps the steps few; the rod slides along the fixed one under
    // gravity tilted by 20 degrees, leaves its end and falls freely for the rest of the second,
    // far beyond the scene's extent.
    const std::string text =
        simulation(3, 1.0, "gravity = [3.355, 0.0, -9.218]") +
        "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 20.0\nrestitution = 0.5\nfriction = 0.2\n" +
        "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 41\nspacing = 0.5e-3\nposition = [0, 0, 0]\n"
        "axis = [1.0, 0.0, 0.0]\nfixed = true\n" +
        rod("[0.008, 0, 1.0e-3]");
    const fs::path out = fs::temp_directory_path() / "rodem_slide_off";
    fs::remove_all(out);
    const RunReport rep = run(load_scene_from_string(text, "slide.toml"), {out.string(), true, ""});
    BOOST_TEST(rep.steps > 0);
    std::ifstream in(out / "final_state.csv");
    std::string header, fixed_row, row;
    std::getline(in, header), std::getline(in, fixed_row), std::getline(in, row);
    const double z = std::stod(row.substr(row.find(',', row.find(',', row.find(',') + 1) + 1) + 1));
    BOOST_TEST(z < -1.0);  // fell freely, about 4 m
}

BOOST_AUTO_TEST_SUITE_END()
