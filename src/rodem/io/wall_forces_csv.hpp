// SPDX-License-Identifier: MIT
// wall_forces.csv: the force the bodies exert on each wall of the scene ([output]
// wall_forces_every), and its torque about the wall's centre, from the contacts the force pass
// recorded; and contacts.csv, the contacts of the last recorded pass.
#pragma once
#include <string>

#include "rodem/solver.hpp"

namespace rodem {

inline constexpr const char* wall_forces_header = "t,wall,fx,fy,fz,tx,ty,tz\n";
inline constexpr const char* contacts_header = "a,b,x,y,z,nx,ny,nz,fn,ft\n";

/// One row per wall of the scene (a mesh is one wall): the sums over the recorded contacts, in
/// their order (the lists' blocks in order: the same bits for any number of threads).
template <int Dim>
std::string wall_force_rows(const Solver<Dim>& solver, int n_scene_walls);

/// The recorded contacts, one row each: bodies a and b by id (b = -1 - wall for a wall), the
/// point, the unit normal from a to b, the normal and tangential force magnitudes [N].
template <int Dim>
std::string contact_rows(const Solver<Dim>& solver);

}  // namespace rodem
