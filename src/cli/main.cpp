// SPDX-License-Identifier: MIT
// rodem command line: `rodem run SCENE.toml [--out DIR] [--set key=value]... [--scale S] [--threads N]
// [--fixed-threads] [--restart CHECKPOINT] [--allow-unstable] [--force] [--overwrite] [--quiet]`,
// `rodem check SCENE.toml [--set key=value]... [--scale S] [--allow-unstable] [--force]`,
// `rodem keys [--markdown]` (README, "The command line").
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

#include "rodem/parallel/comm.hpp"
#include "rodem/run/run.hpp"
#include "rodem/solver.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/team.hpp"

namespace {

/// A finite number > 0 (CLI11's PositiveNumber lets nan through and prints a long range). Every
/// numeric option is read by strtod, so `1e3` and `1000` are one value; the text passed on is that
/// value (for an integer, its digits).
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
            s = integer ? fmt::format("{}", static_cast<int>(v)) : fmt::format("{:.17g}", v);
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

/// The build's optional parts, for --version.
std::string build_features() {
    std::string f = "OpenMP";
#ifndef _OPENMP
    f = "";
#endif
    const std::string mpi = rodem::parallel::Comm::features();
    if (!mpi.empty()) f += (f.empty() ? "" : " ") + mpi;
    // The instruction set (CMake's RODEM_SIMD) and whether products may be fused.
    f += (f.empty() ? "" : " ") + std::string("SIMD=") + RODEM_SIMD_NAME + (RODEM_FMA_ON ? "+FMA" : "");
    return f;
}

/// What the command line gave.
struct CommandLine {
    std::string scene_path, out_dir, restart;
    double scale = 0.0;
    std::vector<std::string> overrides;
    bool quiet = false, allow_unstable = false, force = false, overwrite = false, fixed_threads = false;
    bool markdown = false;
    int threads = 0;
    CLI::App* run = nullptr;
    CLI::App* check = nullptr;
    CLI::App* keys = nullptr;
    CLI::Option* out = nullptr;
};

void define_run(CLI::App& app, CommandLine& c) {
    c.run = app.add_subcommand("run", "run a scene to its duration and write its outputs");
    auto* run = c.run;
    run->add_option("scene", c.scene_path, "scene file (TOML)")->required();
    c.out = run->add_option("--out", c.out_dir, "output directory (default: [output] directory)");
    run->add_option("--set", c.overrides, "override a scene key, e.g. --set simulation.duration=0.1");
    run->add_flag("--quiet", c.quiet, "no progress or summary line");
    run->add_option("--restart", c.restart, "continue from a checkpoint file (OUTDIR/checkpoints/*.ckpt)");
    run->add_option("--scale", c.scale, "make the scene larger: sources pour scale times more rods into a container "
                                        "scale^(1/dim) times wider (sets simulation.scale)")
        ->transform(FinitePositive(false));
    run->add_flag("--allow-unstable", c.allow_unstable, "accept a time step above the stability limit");
    run->add_option("--threads", c.threads,
                    "most OpenMP threads (default: OMP_NUM_THREADS if set, else the cores this process may use; "
                    "results are bit-identical for any count)")
        ->transform(FinitePositive(true));
    run->add_flag("--fixed-threads", c.fixed_threads,
                  "always run the full thread count (default: fewer while fewer run faster, as on a busy machine)");
    run->add_flag("--force", c.force, "run past the limits on steps, bodies, output size and memory");
    run->add_flag("--overwrite", c.overwrite, "remove the outputs of an earlier run in the output directory first");
}

void define_check_and_keys(CLI::App& app, CommandLine& c) {
    c.check = app.add_subcommand("check", "validate a scene as run does before step 1 and print its time step, "
                                          "stability limit, steps, bodies, spheres and estimated output");
    c.check->add_option("scene", c.scene_path, "scene file (TOML)")->required();
    c.check->add_option("--set", c.overrides, "override a scene key");
    c.check->add_option("--scale", c.scale, "as for run")->transform(FinitePositive(false));
    c.check->add_flag("--allow-unstable", c.allow_unstable, "as for run");
    c.check->add_flag("--force", c.force, "as for run");
    c.keys = app.add_subcommand("keys", "list every scene key (type, unit, range, default, meaning)");
    c.keys->add_flag("--markdown", c.markdown, "print docs/scenes.md instead of tab-separated lines");
}

void print_keys(bool markdown) {
    if (markdown) {
        fmt::print("{}", rodem::scene_keys_markdown());
    } else {
        for (const auto& k : rodem::scene_keys())
            fmt::print("{}.{}\t{}\t{}\t{}\t{}\t{}\n", k.table, k.name, k.type, k.unit, k.range, k.fallback, k.meaning);
    }
}

void set_threads(const CommandLine& c) {
#ifdef _OPENMP
    // The solver's team shrinks while fewer threads run faster (rodem/team.hpp), so using every
    // core the process may run on is safe on a shared machine too.
    if (c.threads > 0)
        omp_set_num_threads(c.threads);
    else if (!std::getenv("OMP_NUM_THREADS"))
        omp_set_num_threads(usable_cores());
#endif
    rodem::TeamGovernor::adaptive_by_default = !c.fixed_threads;
}

/// `rodem run` or `rodem check`; returns the exit code.
int run_or_check(CommandLine& c) {
    // (MPI starts only under a launcher: a plain run is one process without it.)
    const bool launched = rodem::parallel::Comm::launched();
    const bool root = !launched || rodem::parallel::Comm::world().root();
    const int n_processes = launched ? rodem::parallel::Comm::world().size() : 1;
    try {
        if (c.scale > 0.0) c.overrides.push_back(fmt::format("simulation.scale={:.17g}", c.scale));
        if (c.out->count() > 0 && c.out_dir.empty()) throw rodem::SceneError("--out: the output directory must not be empty");
        rodem::Scene scene = rodem::load_scene(c.scene_path, c.overrides);
        scene.allow_unstable = c.allow_unstable;
        const rodem::RunOptions options{c.out_dir, c.quiet, c.restart, c.force, c.overwrite};
        if (c.check->parsed()) {
            long poured = 0;  // (by the end of the run: a source may stop after it)
            for (const auto& src : scene.sources) {
                const double due = std::floor((scene.simulation.duration - src.start) * src.rate) + 1.0;
                poured += scene.simulation.duration >= src.stop ? src.total()
                                                                 : std::min(src.total(), static_cast<long>(due));
            }
            const std::string plan = rodem::check(scene, options);
            if (root)
                fmt::print("{}: valid {}D scene, {} rods, {} walls, {} sources pouring {} rods\n{}", c.scene_path,
                           scene.simulation.dimension, scene.rods.size(), scene.walls.size(), scene.sources.size(),
                           poured, plan);
            return 0;
        }
        rodem::run(scene, options);
    } catch (const rodem::SceneError& e) {
        // (Every process of a distributed run refuses alike: process 0 says it.)
        if (root) fmt::print(stderr, "{}\n", rodem::override_message(e.what(), c.scene_path, c.overrides));
        return 2;
    } catch (const rodem::SimulationError& e) {
        if (root) fmt::print(stderr, "rodem: error: {}\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        // Possibly this process's alone (a file it could not write): it ends them all.
        if (n_processes > 1) {
            auto& comm = rodem::parallel::Comm::world();
            fmt::print(stderr, "rodem: error: process {}: {}\n", comm.rank(), e.what());
            comm.abort(1);
        }
        fmt::print(stderr, "rodem: error: {}\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rodem: DEM of superposed rigid rods"};
    app.set_version_flag("--version", fmt::format("rodem {}\nfeatures: {}", RODEM_VERSION, build_features()));
    app.require_subcommand(1);
    CommandLine c;
    define_run(app, c);
    define_check_and_keys(app, c);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        fmt::print(stderr, "{}\n", e.what());  // one line, no hint after it
        return 2;
    }
    if (c.keys->parsed()) {
        print_keys(c.markdown);
        return 0;
    }
    set_threads(c);
    return run_or_check(c);
}
