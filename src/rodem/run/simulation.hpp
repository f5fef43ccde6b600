// SPDX-License-Identifier: MIT
// Simulation<Dim>: a validated scene's solver and run-loop state, advanced step by step with the
// run's own phases after each step (the sink, the sources, the discharge statistics) and then
// whatever observers are attached (the command line's output files, its progress line). The one
// run loop of `rodem run` (run.cpp) and of the Python module (python/).
//
// A step, in this order: Solver::step(); the energy guard (every energy_every-th step and at the
// target step); the sink (rods below simulation.sink leave, their mass counted); the sources pour
// what they owe; a statistics row when [output] stats_every divides the step; the observers in
// the order they were attached. A fresh run also runs the phases after the sink at step 0.
#pragma once
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rodem/run/run_checks.hpp"
#include "rodem/run/run_state.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/solver.hpp"

namespace rodem {

template <int Dim>
class Simulation;

/// Something run at the end of each step, after the simulation's own phases.
template <int Dim>
struct StepObserver {
    virtual ~StepObserver() = default;
    /// `first`: step 0 of a fresh run, before any step.
    virtual void after_step(Simulation<Dim>& sim, bool first) = 0;
};

template <int Dim>
class Simulation {
  public:
    /// Steps between energy checks: an instability grows for many more.
    static constexpr long energy_every = 16;

    /// Builds the solver of a validated scene and runs every check `rodem run` makes before
    /// step 1 (SceneError; `force` lifts the forceable limits).
    Simulation(Scene scene, bool force);
    /// The same scene without its bodies, built with another simulation's built_facts(): a
    /// distributed run's other processes, to which process 0 sends the bodies (Domain::distribute).
    Simulation(Scene scene, bool force, std::string_view facts);
    /// What follows from the scene's bodies: the solver's built constants and the plan.
    std::string built_facts() const;
    /// A solver of the scene without bodies, with this one's built constants: to gather a
    /// distributed run's bodies into (Domain::gather), or the serial solver's for a checkpoint.
    std::unique_ptr<Solver<Dim>> bodiless_solver() const {
        return std::make_unique<Solver<Dim>>(scene_, solver_->built_constants());
    }
    // Observers keep references to it (RunOutputs its state): it stays where it was built.
    Simulation(const Simulation&) = delete;
    Simulation& operator=(const Simulation&) = delete;

    /// Continues from a checkpoint of this scene instead of step 0 (SceneError when it is not
    /// one, see restore_checkpoint); `n_steps`: the step the run ends at. Before start().
    void restore(const std::string& path, long n_steps);
    /// The same from a checkpoint file's bytes (`path` names it in the refusals).
    void restore_bytes(std::string_view file, const std::string& path, long n_steps);
    /// Runs `observer` after each step from now on (not owned; it outlives the simulation's use).
    void observe(StepObserver<Dim>& observer) { observers_.push_back(&observer); }
    /// Step 0: a fresh run's phases after the sink, then the energy guard's references. Once,
    /// after the observers are attached and before advance().
    void start();
    /// Steps until solver().steps() == target (SimulationError from a physics guard).
    void advance(long target);

    /// Replaces the solver (a distributed run's end: every body gathered into one, see
    /// Domain::gather); the run's state stays.
    void adopt(std::unique_ptr<Solver<Dim>> solver) { solver_ = std::move(solver); }
    Solver<Dim>& solver() { return *solver_; }
    const Solver<Dim>& solver() const { return *solver_; }
    LoopState& state() { return st_; }
    const LoopState& state() const { return st_; }
    const Scene& scene() const { return scene_; }
    const RunPlan& plan() const { return plan_; }
    bool restarted() const { return restarted_; }
    /// Steps of an [output] period of `every_s` [s]: at least 1; 0 for a period of 0 (off).
    long stride(double every_s) const;
    /// Mobile rods above [output] outlet_height.
    int in_hopper() const;
    /// The sealed checkpoint of the state now (rodem/run/run_state.hpp).
    std::string checkpoint() const { return checkpoint_file(scene_, *solver_, st_); }
    /// The same less every body (what a distributed run's other processes restore).
    std::string checkpoint_without_bodies() const { return checkpoint_file(scene_, *solver_, st_, false); }

  private:
    void after_step(bool first);
    void sink();
    void stats_row();

    Scene scene_;
    std::unique_ptr<Solver<Dim>> solver_;
    RunPlan plan_;
    LoopState st_;
    std::vector<StepObserver<Dim>*> observers_;
    long stats_stride_ = 0;
    bool restarted_ = false;
};

extern template class Simulation<2>;
extern template class Simulation<3>;

/// Step 1 of a fresh run of `scene`, taken on a simulation of its own that writes nothing: what
/// the run would stop on by then (a physics guard, the energy budget) is refused as a SceneError
/// naming the body by its rod or source, as are the constructor's checks. Returns the run's plan.
/// `rodem check` is this; `rodem run` takes it before it writes anything.
template <int Dim>
RunPlan check_first_step(const Scene& scene, bool force);

}  // namespace rodem
