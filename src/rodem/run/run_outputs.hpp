// SPDX-License-Identifier: MIT
// RunOutputs<Dim>: the output files of `rodem run` (docs/outputs.md) as a step observer of a
// Simulation: walls.csv at the start; after each step the ParaView frames (vtk/: rods and walls,
// rods.pvd; frame k at the step nearest k vtk_every, and one at the end), the
// snapshots, the bodies.csv rows and the checkpoints their [output] periods call for; at the end
// final_state.csv, summary.json, discharge.csv, orientation.csv, stress.csv, wall_forces.csv and
// contacts.csv. The force pass records its contacts only on the steps that write them. Every file is written whole
// (atomic), bodies.csv grows as bodies.csv.partial and is renamed at the end.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rodem/io/output.hpp"
#include "rodem/run/simulation.hpp"
#include "rodem/io/csv_series.hpp"
#include "rodem/io/stress_csv.hpp"
#include "rodem/io/wall_forces_csv.hpp"

namespace rodem {

/// The most memory this process has held at once (its peak resident set) [bytes]; 0 where the
/// system does not say. summary.json's peak_memory_bytes (and each process's).
long peak_memory_bytes();

template <int Dim>
class RunOutputs : public StepObserver<Dim> {
  public:
    /// Checks and prepares `dir` (SceneError: a fresh run into another run's outputs without
    /// `overwrite`, a path that cannot be a directory); `restart`: the checkpoint the simulation
    /// was restored from ("" for a fresh run), whose bodies.csv is continued.
    RunOutputs(Simulation<Dim>& sim, const std::filesystem::path& dir, const std::string& restart, bool overwrite);
    void after_step(Simulation<Dim>& sim, bool first) override;
    /// Writes the simulation's checkpoint to `path` (bodies.csv made durable first: the
    /// checkpoint records its length and CRC-32).
    void save(Simulation<Dim>& sim, const std::filesystem::path& path);
    /// The files of the end of a run; `wall_seconds`: the stepping's duration, for summary.json.
    void finish(Simulation<Dim>& sim, double wall_seconds);
    const std::filesystem::path& dir() const { return dir_; }
    /// More members for summary.json (lines of `"key": value,`; a distributed run's processes).
    void add_summary(const std::string& lines) { summary_extra_ += lines; }

  private:
    void write_series() const;
    void write_frame(Simulation<Dim>& sim, const Solver<Dim>& solver);
    /// The solver whose bodies the files list: the simulation's, or in a distributed run every
    /// body gathered (on process 0; collective).
    const Solver<Dim>& view(Simulation<Dim>& sim);
    /// Whether step s writes a row of bodies.csv.
    bool series_due(bool first, long s) const { return every_ > 0 && !first && s % every_ == 0; }
    std::unique_ptr<Solver<Dim>> whole_;  ///< a distributed run's gathered bodies (process 0)
    bool writes_ = true;  ///< this process writes the files (a distributed run's process 0)
    /// Body rows (io/output.hpp); in a periodic box with the unwrapped centres when `unwrapped`.
    std::string rows(const Solver<Dim>& solver, const std::string& prefix, bool unwrapped) const;

    std::filesystem::path dir_;
    std::string summary_extra_;
    std::string restart_;
    const LoopState* st_;
    std::unique_ptr<SeriesFile> series_;
    CsvSeries stress_;  ///< stress.csv ([output] stress_every)
    CsvSeries wall_forces_;  ///< wall_forces.csv ([output] wall_forces_every)
    bool contacts_ = false;        ///< [output] contact_forces
    /// The contacts of the last force pass that recorded them, by id (every process holds all).
    std::vector<ContactRecord<Dim>> last_contacts_;
    /// Whether step s writes something from the contacts: its force pass records them.
    bool records_at(const Simulation<Dim>& sim, long s) const;
    long every_ = 0, vtk_stride_ = 0, ck_stride_ = 0, stats_stride_ = 0;
    double plane_size_ = 0.1;  ///< [m] side of the square a plane wall is drawn as
    std::vector<long> snapshot_steps_;
};

extern template class RunOutputs<2>;
extern template class RunOutputs<3>;

}  // namespace rodem
