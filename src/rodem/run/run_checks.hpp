// SPDX-License-Identifier: MIT
// What `rodem run` refuses before step 1, and `rodem check` with it: a scene too large for the
// neighbour grid or the memory, more bodies, steps or output than the documented limits (unless
// forced), bodies that overlap each other or a wall at the start, what cannot be meant (a duration
// shorter than one time step, coordinates beyond 1e9 times the rods' sphere spacing, a source
// that can pour no rod). Also the run's energy
// guard, which stops a run whose energy grows beyond what its initial state, gravity and the
// sources supply.
#pragma once
#include <string>
#include <vector>

#include "rodem/scene/scene.hpp"
#include "rodem/solver.hpp"

namespace rodem {

/// The limits (README, "Limits and guarantees"). Those marked so are lifted by --force.
struct RunLimits {
    static constexpr double max_steps = 1e9;          ///< forceable
    static constexpr double max_bodies = 1e7;         ///< bodies in the scene plus poured; forceable
    static constexpr double max_output_bytes = 20e9;  ///< estimated output; forceable
    /// Cells the neighbour grid would need at the smallest diameter: beyond, its indices overflow.
    static constexpr double max_grid_cells = 1e15;
};

/// What a run will do, as `rodem check` prints it.
struct RunPlan {
    int dimension = 3;
    double dt = 0.0, stability_limit = 0.0, contact_time_min = 0.0, duration = 0.0;
    long steps = 0;                    ///< to the duration
    long bodies = 0, spheres = 0;      ///< at the start
    long bodies_max = 0, spheres_max = 0;  ///< with everything the sources pour
    double output_bytes = 0.0, memory_bytes = 0.0;  ///< estimates
    double max_overlap = 0.0;  ///< largest overlap at the start [m]
};

/// Checks of the scene alone, before a solver is built from it (SceneError).
void check_scene_size(const Scene& scene, bool force);

/// Every other check; throws SceneError. Call with the solver built from `scene`.
template <int Dim>
RunPlan plan_run(const Scene& scene, const Solver<Dim>& solver, bool force);

/// The lines `rodem check` prints.
std::string describe(const RunPlan& plan);

/// The energy guard's state: per body id, its potential reference g.x and kinetic energy when
/// first seen (NaN: not yet), saved in checkpoints.
struct EnergyBudget {
    std::vector<double> ref;  ///< 2 per id
    double overlap = 0.0;     ///< largest overlap at the start [m] (its elastic energy may turn kinetic)
};

/// Throws SimulationError when the mobile bodies' energy (kinetic, less the work gravity did on
/// each since it was first seen) exceeds twice what they started with plus what the overlaps at
/// the start could release and a small floor.
template <int Dim>
void check_energy(const Solver<Dim>& solver, EnergyBudget& budget);

}  // namespace rodem
