// SPDX-License-Identifier: MIT
// ParaView time series: one VTK XML PolyData file (.vtp) per frame for the rods and one for the
// walls, plus a .pvd index naming both parts of each frame. The arrays are binary: appended,
// zlib-compressed in 32 KiB blocks (VTK's vtkZLibDataCompressor layout), Float32 except ids.
// Each sphere is a point (vertex cell) with point data `radius`, `body_id`, `velocity`,
// `angular_velocity` and `axis` (its body's), so ParaView's Glyph filter (scale by radius) draws
// the spheres; each rod is also a line cell from its first to its last sphere centre. The walls
// file holds the walls acting at the frame's time: polygons (3D) or segments (2D) as they are,
// planes as a square (segment) of side `plane_size` around their point; moving walls and mesh
// triangles at their pose of that time. With contact forces, a third file per frame holds one
// line per touching body pair (centre to centre) or body and wall (centre to contact point),
// with cell data `normal_force`, `tangential_force` (magnitudes [N]) and `force` (the vector on
// the second body), summed over the pair's contacts: force chains.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "rodem/bodies.hpp"
#include "rodem/force_pass.hpp"
#include "rodem/walls.hpp"

namespace rodem {

/// One rods frame (.vtp).
template <int Dim>
std::string vtp_text(const Bodies<Dim>& b);

/// One walls frame (.vtp): the walls active at time t [s].
template <int Dim>
std::string walls_vtp_text(const std::vector<Wall<Dim>>& walls, double t, double plane_size);

/// One contacts frame (.vtp) of the recorded contacts by id (contacts_by_id), the bodies b
/// holding every id they name.
template <int Dim>
std::string contacts_vtp_text(const Bodies<Dim>& b, const std::vector<ContactRecord<Dim>>& contacts);

/// The walls file of a rods frame: vtk/frame_000003.vtp -> vtk/walls_000003.vtp.
std::string walls_frame_name(const std::string& rods_frame);
/// The contacts file of a rods frame: vtk/frame_000003.vtp -> vtk/contacts_000003.vtp.
std::string contacts_frame_name(const std::string& rods_frame);

/// The .pvd index: (time [s], rods file relative to the .pvd) per frame; with_walls adds each
/// frame's walls file (walls_frame_name) as part 1, with_contacts its contacts file as part 2.
std::string pvd_text(const std::vector<std::pair<double, std::string>>& frames, bool with_walls = false,
                     bool with_contacts = false);

}  // namespace rodem
