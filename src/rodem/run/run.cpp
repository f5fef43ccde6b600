// SPDX-License-Identifier: MIT
// `rodem run`: a Simulation with the command line's outputs and progress line attached, stepped
// to the scene's duration (rodem/run/simulation.hpp has the step's phases).
#include "rodem/run/run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "rodem/io/progress.hpp"
#include "rodem/parallel/domain.hpp"
#include "rodem/run/run_outputs.hpp"
#include "rodem/run/simulation.hpp"

namespace rodem {
namespace {

/// The progress line, updated after each step (it reads the clock a few times per second).
template <int Dim>
struct ProgressObserver : StepObserver<Dim> {
    Progress progress;
    ProgressObserver(double t_end, bool quiet) : progress(t_end, quiet) {}
    void after_step(Simulation<Dim>& sim, bool first) override {
        const auto& s = sim.solver();
        if (!first) progress.update(s.time(), s.steps(), s.bodies().n_bodies());
    }
};

template <int Dim>
void print_start(const Simulation<Dim>& sim, long n_steps, const std::string& out_dir) {
    const auto& s = sim.solver();
    fmt::print("rodem: {}D, {} bodies ({} spheres), {} steps of dt = {:.4g} s to t = {:.6g} s{}; writing {}\n", Dim,
               s.bodies().n_bodies(), s.bodies().n_spheres(), n_steps - s.steps(), s.dt(),
               sim.scene().simulation.duration, sim.restarted() ? fmt::format(" from t = {:.6g} s", s.time()) : "",
               out_dir);
    std::fflush(stdout);
}

template <int Dim>
RunReport report_of(const Simulation<Dim>& sim, double wall_seconds, const std::string& out_dir) {
    RunReport rep;
    rep.out_dir = out_dir;
    rep.wall_seconds = wall_seconds;
    rep.steps = sim.solver().steps();
    rep.time_step = sim.solver().dt();
    for (const auto& s : sim.state().sources) rep.inserted += s.inserted, rep.dropped += s.dropped;
    rep.discharged_count = sim.state().discharged_count;
    rep.discharged_mass = sim.state().discharged_mass;
    rep.n_bodies = sim.solver().bodies().n_bodies();
    return rep;
}

template <int Dim>
void print_end(const Simulation<Dim>& sim, const RunReport& rep) {
    const auto& s = sim.solver();
    fmt::print("rodem: {}D, {} bodies ({} spheres), {} steps of dt = {:.4g} s (t_c,min = {:.4g} s) to t = {:.6g} s "
               "in {:.3f} s wall; wrote {}/final_state.csv, summary.json{}\n",
               Dim, s.bodies().n_bodies(), s.bodies().n_spheres(), rep.steps, rep.time_step, s.contact_time_min(),
               s.time(), rep.wall_seconds, rep.out_dir, sim.scene().output.every > 0 ? ", bodies.csv" : "");
    if (!sim.scene().sources.empty() || std::isfinite(sim.scene().simulation.sink))
        fmt::print("rodem: poured {} rods ({} dropped), discharged {} ({:.4g} kg), {} still in the hopper\n",
                   rep.inserted, rep.dropped, rep.discharged_count, rep.discharged_mass, sim.in_hopper());
}

/// Steps to n_steps. A physics guard's error leaves the state that went wrong in
/// checkpoints/abort_t_*.ckpt (restartable with --restart) and names it in the message.
template <int Dim>
void step_to(Simulation<Dim>& sim, RunOutputs<Dim>& outputs, long n_steps) {
    try {
        sim.advance(n_steps);
    } catch (const SimulationError& e) {
        const auto path = outputs.dir() / fmt::format("checkpoints/abort_t_{:011.6f}.ckpt", sim.solver().time());
        std::filesystem::create_directories(path.parent_path());
        outputs.save(sim, path);
        throw SimulationError(std::string(e.what()) + "; state written to " + path.string());
    }
}

/// summary.json's "processes" of a distributed run: per process, the bodies it owns and the
/// ghosts it holds at the end, the most it held at once and its peak memory, what it sent per
/// step (point-to-point messages and bytes), and how often the bodies were shared out afresh
/// (rebuilds per step), and the seconds of each phase of its steps (phase::Phase).
template <int Dim>
std::string processes_json(const Domain<Dim>& domain, parallel::Comm& comm, long steps, long shares) {
    const double per = 1.0 / static_cast<double>(std::max(1L, steps));
    std::string seconds;
    for (int p = 0; p < phase::count; ++p)
        seconds += fmt::format("{}\"{}\": {:.6g}", p ? ", " : "", phase::names[p], domain.phase_seconds()[p]);
    const std::string mine = fmt::format("{{\"owned\": {}, \"ghosts\": {}, \"held_max\": {}, "
                                         "\"peak_memory_bytes\": {}, \"messages_per_step\": {:.6g}, "
                                         "\"bytes_per_step\": {:.6g}, \"shares_per_step\": {:.6g}, "
                                         "\"seconds\": {{{}}}}}",
                                         domain.n_owned(), domain.n_ghosts(), domain.held_max(), peak_memory_bytes(),
                                         comm.messages_sent() * per,
                                         comm.bytes_sent() * per, static_cast<double>(shares) * per, seconds);
    std::string all;
    for (const std::string& p : comm.gather(mine)) all += (all.empty() ? "" : ",\n    ") + p;
    return fmt::format("  \"processes\": [\n    {}\n  ],\n", all);
}

/// Runs `work` on process 0 alone; its refusal (SceneError) ends every process alike.
template <class Work>
void on_root(parallel::Comm& comm, Work&& work) {
    std::string refused;
    if (comm.root()) {
        try {
            work();
        } catch (const SceneError& e) {
            refused = e.what();
        }
    }
    comm.broadcast(refused);
    if (!refused.empty()) throw SceneError(refused);
}

/// A restart on several processes: process 0 reads the checkpoint and restores every body; the
/// others restore the rest of its state (time, box, sources, output series) without the bodies,
/// which reach them in the share-out (Domain::distribute).
template <int Dim>
void restore_shared(Simulation<Dim>& sim, const std::string& path, long n_steps, parallel::Comm& comm) {
    std::string rest;
    on_root(comm, [&] {
        sim.restore(path, n_steps);
        rest = sim.checkpoint_without_bodies();
    });
    comm.broadcast(rest);
    if (!comm.root()) sim.restore_bytes(rest, path, n_steps);
}

/// The simulation of a run on several processes: process 0 builds the scene's bodies; the others
/// build the rest of it with what process 0 derived from them (the time step, the skin, the
/// plan), so that no process but 0 ever holds every body.
template <int Dim>
std::unique_ptr<Simulation<Dim>> build_shared(const Scene& scene, bool force, parallel::Comm& comm) {
    std::unique_ptr<Simulation<Dim>> made;
    std::string facts;
    on_root(comm, [&] {
        made = std::make_unique<Simulation<Dim>>(scene, force);
        facts = made->built_facts();
    });
    comm.broadcast(facts);
    if (!comm.root()) made = std::make_unique<Simulation<Dim>>(scene, force, facts);
    return made;
}

/// `rodem run` on several processes (parallel/domain.hpp): every process checks the whole scene;
/// process 0 alone builds or restores its bodies and shares them out; each process steps its
/// share; process 0 writes the outputs, of every body gathered to it.
template <int Dim>
RunReport run_shared(const Scene& scene, const RunOptions& opt, parallel::Comm& comm) {
    // Step 1 on a copy, on process 0 alone (a copy of the whole scene is memory every process
    // would hold at once).
    on_root(comm, [&] {
        if (opt.restart.empty()) check_first_step<Dim>(scene, opt.force);  // (as a serial run)
    });
    const std::unique_ptr<Simulation<Dim>> made = build_shared<Dim>(scene, opt.force, comm);
    Simulation<Dim>& sim = *made;
    const long n_steps = sim.plan().steps;
    // A checkpoint holds every body, whoever wrote it: process 0 restores them.
    if (!opt.restart.empty()) restore_shared(sim, opt.restart, n_steps, comm);
    Domain<Dim> domain(comm);
    try {
        domain.distribute(sim.solver());
    } catch (const DomainError& e) {
        scene.fail(scene.simulation.line, "simulation", e.what());
    }
    const std::string out_dir = opt.out_dir.empty() ? scene.output.directory : opt.out_dir;
    // (Every process holds the outputs' state; process 0 writes the files.)
    RunOutputs<Dim> outputs(sim, out_dir, opt.restart, opt.overwrite);
    const bool quiet = opt.quiet || !comm.root();
    if (!quiet) print_start(sim, n_steps, out_dir);
    ProgressObserver<Dim> progress(scene.simulation.duration, quiet);
    sim.observe(outputs);
    sim.observe(progress);
    const auto start = std::chrono::steady_clock::now();
    sim.start();
    progress.progress.reset(sim.solver().time(), sim.solver().steps());
    const long first_step = sim.solver().steps(), first_share = domain.shares();
    comm.reset_traffic();
    domain.reset_phases();
    sim.advance(n_steps);
    const std::string processes =
        processes_json(domain, comm, sim.solver().steps() - first_step, domain.shares() - first_share);
    progress.progress.done();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // The outputs of the end read every body: process 0 holds them all from here on.
    auto whole = sim.bodiless_solver();
    domain.gather(sim.solver(), *whole);
    sim.adopt(std::move(whole));
    RunReport rep = report_of(sim, wall, out_dir);
    outputs.add_summary(processes);
    outputs.finish(sim, wall);
    if (!quiet) print_end(sim, rep);
    return rep;
}

template <int Dim>
RunReport run_dim(const Scene& scene, const RunOptions& opt) {
    if (parallel::Comm::launched())
        if (auto& comm = parallel::Comm::world(); comm.size() > 1) return run_shared<Dim>(scene, opt, comm);
    // Everything that can refuse the run does so before anything is written: a fresh run takes
    // its first step on a copy first, as `rodem check` does.
    if (opt.restart.empty()) check_first_step<Dim>(scene, opt.force);
    Simulation<Dim> sim(scene, opt.force);
    const long n_steps = sim.plan().steps;
    if (!opt.restart.empty()) sim.restore(opt.restart, n_steps);
    const std::string out_dir = opt.out_dir.empty() ? scene.output.directory : opt.out_dir;
    RunOutputs<Dim> outputs(sim, out_dir, opt.restart, opt.overwrite);
    if (!opt.quiet) print_start(sim, n_steps, out_dir);
    ProgressObserver<Dim> progress(scene.simulation.duration, opt.quiet);
    sim.observe(outputs);
    sim.observe(progress);
    const auto start = std::chrono::steady_clock::now();
    sim.start();
    progress.progress.reset(sim.solver().time(), sim.solver().steps());
    step_to(sim, outputs, n_steps);
    progress.progress.done();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outputs.finish(sim, wall);
    const RunReport rep = report_of(sim, wall, out_dir);
    if (!opt.quiet) print_end(sim, rep);
    return rep;
}

}  // namespace

RunReport run(const Scene& scene, const RunOptions& options) {
    return scene.simulation.dimension == 2 ? run_dim<2>(scene, options) : run_dim<3>(scene, options);
}

std::string check(const Scene& scene, const RunOptions& options) {
    if (scene.simulation.dimension == 2) return describe(check_first_step<2>(scene, options.force));
    return describe(check_first_step<3>(scene, options.force));
}

}  // namespace rodem
