// SPDX-License-Identifier: MIT
// run(): load-free entry that runs a validated scene to its duration and writes the outputs
// (final_state.csv, bodies.csv, summary.json; with sources, a sink or [output] series keys also
// discharge.csv, orientation.csv, vtk/ + rods.pvd, snapshots/, walls.csv, checkpoints/). Used by
// the command line and the tests.
#pragma once
#include <string>

#include "rodem/scene/scene.hpp"

namespace rodem {

struct RunOptions {
    std::string out_dir;  ///< overrides [output] directory when not empty
    bool quiet = false;
    /// A checkpoint file to continue from (rodem run --restart): the run resumes at its time and
    /// the time series (discharge.csv, orientation.csv, rods.pvd, bodies.csv) continue it.
    std::string restart;
    /// Run past the limits on steps, bodies, output size and memory (rodem/run/run_checks.hpp).
    bool force = false;
    /// A fresh run into a directory holding another run's outputs removes them first (else it
    /// is refused).
    bool overwrite = false;
};

struct RunReport {
    long steps = 0;
    double time_step = 0.0;
    double wall_seconds = 0.0;
    std::string out_dir;
    long inserted = 0;          ///< rods poured by sources
    long dropped = 0;           ///< rods sources could not place
    long discharged_count = 0;  ///< rods removed by the sink
    double discharged_mass = 0.0;  ///< [kg]
    int n_bodies = 0;           ///< bodies in the system at the end
};

/// Runs the scene. Everything it refuses (SceneError) it refuses before writing anything.
RunReport run(const Scene& scene, const RunOptions& options);

/// What `rodem check` prints: the time step and its limit, the steps, bodies and spheres, the
/// estimated output and memory; refuses (SceneError) what run() refuses before step 1 or would
/// stop on at step 1 (check_first_step), except what depends on the output directory or a
/// checkpoint.
std::string check(const Scene& scene, const RunOptions& options);

}  // namespace rodem
