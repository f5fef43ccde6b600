// SPDX-License-Identifier: MIT
// The run loop's own state beside the solver's, and the checkpoint that holds both: the fixed
// part of the scene (rodem/run/restart.hpp), the sources' generators, the counters, the time series
// so far, the length and CRC-32 of bodies.csv so far, the energy guard's references, and the
// solver's state (rodem/io/checkpoint.hpp seals it all with a header and checksums).
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "rodem/run/insert.hpp"
#include "rodem/run/run_checks.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/solver.hpp"

namespace rodem {

struct LoopState {
    std::vector<SourceState> sources;
    double discharged_mass = 0.0;
    long discharged_count = 0;
    double last_stats_t = 0.0, last_stats_mass = 0.0;
    bool have_stats = false;
    std::vector<std::pair<double, std::string>> frames;  ///< ParaView frames so far
    std::string discharge_rows, orientation_rows;        ///< time-series rows so far
    int series_every = 0;            ///< [output] every of bodies.csv (0: none)
    std::uint64_t series_bytes = 0;  ///< bodies.csv so far
    std::uint32_t series_crc = 0;
    EnergyBudget energy;
};

/// The sealed checkpoint file of this state; without bodies, that of the same state less every
/// body (Solver::save_state): what a distributed run's other processes restore.
template <int Dim>
std::string checkpoint_file(const Scene& scene, const Solver<Dim>& solver, const LoopState& st,
                            bool with_bodies = true);

/// Restores the checkpoint at `path` into a solver and loop state built from `scene`; refuses
/// (SceneError `path: problem`) a file that is corrupt, of another format, of a scene that
/// differs in its fixed part, or at or past the end of the run (`n_steps`).
template <int Dim>
void restore_checkpoint(const std::string& path, const Scene& scene, long n_steps, Solver<Dim>& solver, LoopState& st);
/// The same from a checkpoint file's bytes (`path` names it in the refusals).
template <int Dim>
void restore_checkpoint_bytes(std::string_view file, const std::string& path, const Scene& scene, long n_steps,
                              Solver<Dim>& solver, LoopState& st);

}  // namespace rodem
