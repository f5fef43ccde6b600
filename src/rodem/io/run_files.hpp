// SPDX-License-Identifier: MIT
// The contents of the run's summary and geometry files: summary.json (the run and every body's
// mass properties, in id order), walls.csv (the walls, for pictures) and the snapshots'
// rods_t*.csv (each rod as the segment between its end sphere centres).
#pragma once
#include <string>

#include "rodem/bodies.hpp"

namespace rodem {

template <int Dim>
class Solver;

/// summary.json after a run of wall_seconds [s]; `extra` holds more top-level members (each
/// line `  "key": value,`).
template <int Dim>
std::string summary_json(const Solver<Dim>& solver, double wall_seconds, const std::string& extra);
/// walls.csv: a plane as its point and normal, a facet as its vertices.
template <int Dim>
std::string walls_csv(const Solver<Dim>& solver);
/// Rods as segments between their end sphere centres, for the PNG snapshots.
template <int Dim>
std::string snapshot_csv(const Bodies<Dim>& b);

}  // namespace rodem
