// SPDX-License-Identifier: MIT
// rodem command line: `rodem run SCENE.toml [--out DIR] [--set key=value]... [--quiet] [--scale S]
// [--restart CHECKPOINT] [--threads N] [--fixed-threads]`, `rodem check SCENE.toml`, `rodem keys [--markdown]`.
#include <fmt/format.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <sched.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>

#include "rodem/run.hpp"
#include "rodem/scene_toml.hpp"
#include "rodem/team.hpp"

namespace {

/// A finite number > 0 (CLI11's PositiveNumber lets nan through and prints a long range).
struct FinitePositive : CLI::Validator {
    explicit FinitePositive(bool integer) {
        name_ = integer ? "POSITIVE INTEGER" : "POSITIVE";
        func_ = [integer](std::string& s) -> std::string {
            char* end = nullptr;
            errno = 0;
            const double v = std::strtod(s.c_str(), &end);
            if (end == s.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v) || !(v > 0.0))
                return fmt::format("must be a finite number > 0 (got {})", s);
            if (integer && (v != std::floor(v) || v > 4096))
                return fmt::format("must be a whole number from 1 to 4096 (got {})", s);
            return "";
        };
    }
};

/// The cores this process may run on (its affinity mask: a cluster job's share, taskset).
int usable_cores() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof(set), &set) != 0) return 1;
    return std::max(1, CPU_COUNT(&set));
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rodem: DEM of superposed rigid rods"};
    app.set_version_flag("--version", fmt::format("rodem {}", RODEM_VERSION));
    app.require_subcommand(1);
    auto* run = app.add_subcommand("run", "run a scene to its duration and write its outputs");
    std::string scene_path, out_dir, restart;
    double scale = 0.0;
    std::vector<std::string> overrides;
    bool quiet = false, allow_unstable = false, force = false, overwrite = false;
    int threads = 0;
    run->add_option("scene", scene_path, "scene file (TOML)")->required();
    auto* out_opt = run->add_option("--out", out_dir, "output directory (default: [output] directory)");
    run->add_option("--set", overrides, "override a scene key, e.g. --set simulation.duration=0.1");
    run->add_flag("--quiet", quiet, "no progress or summary line");
    run->add_option("--restart", restart, "continue from a checkpoint file (OUTDIR/checkpoints/*.ckpt)");
    run->add_option("--scale", scale, "make the scene larger: sources pour scale times more rods into a container "
                                      "scale^(1/dim) times wider (sets simulation.scale)")
        ->check(FinitePositive(false));
    run->add_flag("--allow-unstable", allow_unstable, "accept a time step above the stability limit");
    bool fixed_threads = false;
    run->add_option("--threads", threads,
                    "most OpenMP threads (default: OMP_NUM_THREADS if set, else the cores this process may use; "
                    "results are bit-identical for any count)")
        ->check(FinitePositive(true));
    run->add_flag("--fixed-threads", fixed_threads,
                  "always run the full thread count (default: fewer while fewer run faster, as on a busy machine)");
    run->add_flag("--force", force, "run past the limits on steps, bodies, output size and memory");
    run->add_flag("--overwrite", overwrite, "remove the outputs of an earlier run in the output directory first");
    auto* check = app.add_subcommand("check", "validate a scene as run does before step 1 and print its time step, "
                                              "stability limit, steps, bodies, spheres and estimated output");
    check->add_option("scene", scene_path, "scene file (TOML)")->required();
    check->add_option("--set", overrides, "override a scene key");
    check->add_option("--scale", scale, "as for run")->check(FinitePositive(false));
    check->add_flag("--allow-unstable", allow_unstable, "as for run");
    check->add_flag("--force", force, "as for run");
    auto* keys = app.add_subcommand("keys", "list every scene key (type, unit, range, default, meaning)");
    bool markdown = false;
    keys->add_flag("--markdown", markdown, "print docs/scenes.md instead of tab-separated lines");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        fmt::print(stderr, "{}\n", e.what());  // one line, no hint after it
        return 2;
    }
    if (keys->parsed()) {
        if (markdown) {
            fmt::print("{}", rodem::scene_keys_markdown());
        } else {
            for (const auto& k : rodem::scene_keys())
                fmt::print("{}.{}\t{}\t{}\t{}\t{}\t{}\n", k.table, k.name, k.type, k.unit, k.range, k.fallback, k.meaning);
        }
        return 0;
    }
#ifdef _OPENMP
    // The solver's team shrinks while fewer threads run faster (rodem/team.hpp), so using every
    // core the process may run on is safe on a shared machine too.
    if (threads > 0)
        omp_set_num_threads(threads);
    else if (!std::getenv("OMP_NUM_THREADS"))
        omp_set_num_threads(usable_cores());
#endif
    rodem::TeamGovernor::adaptive_by_default = !fixed_threads;
    try {
        if (scale > 0.0) overrides.push_back(fmt::format("simulation.scale={:.17g}", scale));
        if (out_opt->count() > 0 && out_dir.empty()) throw rodem::SceneError("--out: the output directory must not be empty");
        rodem::Scene scene = rodem::load_scene(scene_path, overrides);
        scene.allow_unstable = allow_unstable;
        const rodem::RunOptions options{out_dir, quiet, restart, force, overwrite};
        if (check->parsed()) {
            long poured = 0;
            for (const auto& src : scene.sources) poured += src.total();
            const std::string plan = rodem::check(scene, options);
            fmt::print("{}: valid {}D scene, {} rods, {} walls, {} sources pouring {} rods\n{}", scene_path,
                       scene.simulation.dimension, scene.rods.size(), scene.walls.size(), scene.sources.size(), poured,
                       plan);
            return 0;
        }
        rodem::run(scene, options);
    } catch (const rodem::SceneError& e) {
        fmt::print(stderr, "{}\n", rodem::override_message(e.what(), scene_path, overrides));
        return 2;
    } catch (const std::exception& e) {
        fmt::print(stderr, "rodem: error: {}\n", e.what());
        return 1;
    }
    return 0;
}
