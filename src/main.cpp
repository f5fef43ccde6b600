// SPDX-License-Identifier: MIT
// rodem command line: `rodem run SCENE.toml [--out DIR] [--set key=value]... [--quiet]`.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <exception>

#include "rodem/run.hpp"
#include "rodem/scene_toml.hpp"

int main(int argc, char** argv) {
    CLI::App app{"rodem: DEM of superposed rigid rods"};
    app.require_subcommand(1);
    auto* run = app.add_subcommand("run", "run a scene to its duration and write its outputs");
    std::string scene_path, out_dir;
    std::vector<std::string> overrides;
    bool quiet = false, allow_unstable = false;
    run->add_option("scene", scene_path, "scene file (TOML)")->required();
    run->add_option("--out", out_dir, "output directory (default: [output] directory)");
    run->add_option("--set", overrides, "override a scene key, e.g. --set simulation.duration=0.1");
    run->add_flag("--quiet", quiet, "no progress or summary line");
    run->add_flag("--allow-unstable", allow_unstable, "accept a time step above the stability limit");
    auto* check = app.add_subcommand("check", "validate a scene and print its time step");
    check->add_option("scene", scene_path, "scene file (TOML)")->required();
    check->add_option("--set", overrides, "override a scene key");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    try {
        rodem::Scene scene = rodem::load_scene(scene_path, overrides);
        scene.allow_unstable = allow_unstable;
        if (check->parsed()) {
            fmt::print("{}: valid {}D scene, {} rods, {} walls\n", scene_path, scene.simulation.dimension,
                       scene.rods.size(), scene.walls.size());
            return 0;
        }
        rodem::run(scene, {out_dir, quiet});
    } catch (const rodem::SceneError& e) {
        fmt::print(stderr, "{}\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        fmt::print(stderr, "rodem: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
