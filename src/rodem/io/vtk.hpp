// SPDX-License-Identifier: MIT
// ParaView time series: one VTK XML PolyData file (.vtp) per frame plus a .pvd index. Each sphere
// is a point (vertex cell) with point data `radius`, `body_id`, `velocity` and `axis` (its rod's
// unit axis), so ParaView's Glyph filter (scale by radius) draws the spheres; each rod is also a
// line cell from its first to its last sphere centre, with cell data `body_id`.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "rodem/bodies.hpp"

namespace rodem {

/// The text of one .vtp frame (ASCII, exact to 9 significant digits).
template <int Dim>
std::string vtp_text(const Bodies<Dim>& b);

/// The text of a .pvd index: (time [s], file relative to the .pvd) per frame.
std::string pvd_text(const std::vector<std::pair<double, std::string>>& frames);

}  // namespace rodem
