// SPDX-License-Identifier: MIT
// What run refuses before step 1, and check with it: overlaps at the start naming both bodies,
// a scene beyond the neighbour grid, more steps, bodies or output than the limits unless
// forced. And the guard: valid physics (a rod sliding off a fixed rod and falling freely) runs,
// an unstable run stops.
#include <fmt/format.h>

#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <vector>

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

/// The message run() refuses `text` with ("" when it runs); `wrote`: whether its output
/// directory exists afterwards.
std::string run_refusal(const std::string& text, bool& wrote) {
    const fs::path out = fs::temp_directory_path() / "rodem_first_step";
    fs::remove_all(out);
    std::string m;
    try {
        (void)run(load_scene_from_string(text, "c.toml"), {out.string(), true, ""});
    } catch (const SceneError& e) {
        m = e.what();
    }
    wrote = fs::exists(out);
    return m;
}

/// vec() for any magnitude (std::to_string writes 1e200 as 201 digits).
std::string vecg(int dim, double horizontal, double up) {
    return dim == 3 ? fmt::format("[{:.17g}, 0.0, {:.17g}]", horizontal, up) : fmt::format("[{:.17g}, {:.17g}]", horizontal, up);
}

/// A rod of `dim` with `extra` keys, above a floor and clear of it.
std::string lone_rod(int dim, const std::string& extra) {
    return "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " +
           vec(dim, 0.0, 0.7e-3) + "\naxis = " + vec(dim, 1.0, 0.0) + "\n" + extra + "\n";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(run_checks)

BOOST_AUTO_TEST_CASE_TEMPLATE(check_refuses_what_the_first_step_stops_on, D, Dims) {
    // Each way run's step 0 or step 1 stops (the energy budget, the overlap guard, a state gone
    // non-finite): check refuses it with the body's rod, and run refuses it before writing.
    constexpr int dim = D::value;
    const std::string spin = dim == 3 ? "angular_velocity = [0.0, 1e200, 0.0]" : "angular_velocity = 1e200";
    const std::string base = simulation(dim, 0.01) + material();
    const std::vector<std::string> scenes = {
        base + lone_rod(dim, "velocity = " + vecg(dim, 1e200, 0.0)) + floor_wall(dim),
        base + lone_rod(dim, spin) + floor_wall(dim),
        simulation(dim, 0.01, "gravity = " + vecg(dim, 0.0, -1e300)) + material() + lone_rod(dim, "") + floor_wall(dim),
        base + lone_rod(dim, "velocity = " + vec(dim, 0.0, -5000.0)) + floor_wall(dim),  // through the floor in one step
    };
    for (const auto& text : scenes) {
        const std::string m = refusal(text);
        BOOST_TEST_CONTEXT(text) {
            BOOST_TEST(m.find("c.toml:") == 0u, m);
            BOOST_TEST(m.find(": rod[0]: the run would stop at step ") != std::string::npos, m);
            BOOST_TEST(m.find("-1") == std::string::npos, m);
            bool wrote = true;
            BOOST_TEST(run_refusal(text, wrote) == m);
            BOOST_TEST(!wrote);
        }
    }
    // A body a source poured is named by its source.
    const std::string poured = base + "[[source]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nrate = 100\n"
                                      "stop = 0.01\nvelocity = " + vecg(dim, 0.0, -1e200) + "\nregion_min = " +
                               vec(dim, 0.0, 0.01) + "\nregion_max = " + vec(dim, 0.0, 0.01) + "\n";
    BOOST_TEST(refusal(poured).find(": source[0]: the rod it poured as body 0: the run would stop") != std::string::npos,
               refusal(poured));
    // A scene that runs is not refused.
    BOOST_TEST(refusal(base + lone_rod(dim, "velocity = " + vec(dim, 0.0, -1.0)) + floor_wall(dim)).empty());
}

BOOST_AUTO_TEST_CASE_TEMPLATE(what_cannot_be_meant_is_refused, D, Dims) {
    constexpr int dim = D::value;
    const std::string base = simulation(dim, 0.01) + material();
    auto source = [&](const std::string& lo, const std::string& hi, const std::string& times = "stop = 0.01") {
        return "[[source]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nrate = 100\n" + times + "\nregion_min = " +
               lo + "\nregion_max = " + hi + "\n";
    };
    const std::string side = "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + vec(dim, -0.005, 0.0) +
                             "\nnormal = " + vec(dim, 1.0, 0.0) + "\n";
    struct Case {
        std::string text, expect;
    };
    const std::vector<Case> cases = {
        {"[simulation]\ndimension = " + std::to_string(dim) + "\nduration = 1e-300\n" + material() + lone_rod(dim, "") + floor_wall(dim),
         "simulation.duration: 1e-300 s is shorter than one time step"},
        {base + "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-300\nspheres = 1\nposition = " + vec(dim, 0.0, 0.01) + "\n",
         "rod[0].position: a coordinate of 0.01 m is more than 1e+09 times the finest length"},
        {base + "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " +
             vecg(dim, 1e300, 0.0) + "\n",
         "rod[0].position: a coordinate of 1e+300 m"},
        {base + source(vec(dim, -0.004, -0.02), vec(dim, 0.004, -0.01)) + floor_wall(dim),
         "source[0].region_min: the region lies wholly behind wall[0]"},
        {base + source(vec(dim, -0.02, 0.01), vec(dim, -0.01, 0.02)) + floor_wall(dim) + side,
         "source[0].region_min: the region lies wholly behind wall[1]"},
        {base + source(vec(dim, 0.0, 0.01), vec(dim, 0.0, 0.02), "start = 5\nstop = 6") + floor_wall(dim),
         "source[0].start: 5 s is not before simulation.duration = 0.01 s"},
        {simulation(dim, 0.01) + "[output]\nsnapshots = [5.0]\n" + material() + lone_rod(dim, "") + floor_wall(dim),
         "output.snapshots: 5 s is beyond simulation.duration = 0.01 s"},
        {base.substr(0, base.find("name = \"m\"")) + "name = \"\"\n" + lone_rod(dim, ""),
         "material[0].name: must not be empty"},
    };
    for (const auto& c : cases) {
        const std::string m = refusal(c.text);
        BOOST_TEST_CONTEXT(c.text) {
            BOOST_TEST(m.find("c.toml:") == 0u, m);
            BOOST_TEST(m.find(c.expect) != std::string::npos, m);
            BOOST_TEST(m.find('\n') == std::string::npos);
        }
    }
    // A region partly behind a wall still pours (what it cannot place it drops, with a warning).
    BOOST_TEST(refusal(base + source(vec(dim, -0.004, -0.01), vec(dim, 0.004, 0.01)) + floor_wall(dim) + side).empty());
    // A periodic box or shear offset beyond the rods' precision.
    const std::string box = dim == 3 ? "periodic = [true, true, true]\n" : "periodic = [true, true]\n";
    auto all = [&](double v) { return dim == 3 ? fmt::format("[{0}, {0}, {0}]", v) : fmt::format("[{0}, {0}]", v); };
    auto periodic = [&](const std::string& lo, const std::string& hi, const std::string& extra) {
        return simulation(dim, 0.01, box + "box_min = " + lo + "\nbox_max = " + hi + "\n" + extra) + material() +
               lone_rod(dim, "");
    };
    BOOST_TEST(refusal(periodic(all(-1e300), all(1e300), ""))
                       .find("simulation.box_min: a coordinate of 1e+300 m") != std::string::npos,
               refusal(periodic(all(-1e300), all(1e300), "")));
    const std::string sheared = periodic(all(-0.01), all(0.01), "shear_rate = 1.0\nshear_offset = 1e300");
    BOOST_TEST(refusal(sheared).find("simulation.shear_offset: a coordinate of 1e+300 m") != std::string::npos,
               refusal(sheared));
}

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
