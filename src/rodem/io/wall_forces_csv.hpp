// SPDX-License-Identifier: MIT
// wall_forces.csv: the force the bodies exert on each wall of the scene ([output]
// wall_forces_every), and its torque about the wall's centre, from the contacts the force pass
// recorded; and contacts.csv, the contacts of the last recorded pass.
#pragma once
#include <string>
#include <vector>

#include "rodem/solver.hpp"

namespace rodem {

inline constexpr const char* wall_forces_header = "t,wall,fx,fy,fz,tx,ty,tz\n";
inline constexpr const char* contacts_header = "a,b,x,y,z,nx,ny,nz,fn,ft\n";

/// The recorded contacts, every one once over the processes of a distributed run, on process 0
/// (which alone writes them; the others get none), the lower id first as the lists pair them, in
/// order of (ids, spheres): the same rows for any list layout, thread count or decomposition.
/// Collective.
template <int Dim>
std::vector<ContactRecord<Dim>> contacts_by_id(const Solver<Dim>& solver);

/// One row per wall of the scene (a mesh is one wall) at time t [s]: the sums over the
/// contacts (by id, as contacts_by_id gives them) with walls.
template <int Dim>
std::string wall_force_rows(const std::vector<ContactRecord<Dim>>& by_id, const std::vector<Wall<Dim>>& walls,
                            double t, int n_scene_walls);

/// The contacts (by id), one row each: bodies a and b by id (b = -1 - wall for a wall), the
/// point, the unit normal from a to b, the normal and tangential force magnitudes [N].
template <int Dim>
std::string contact_rows(const std::vector<ContactRecord<Dim>>& by_id, const std::vector<Wall<Dim>>& walls);

}  // namespace rodem
