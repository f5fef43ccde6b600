// SPDX-License-Identifier: MIT
// The periodic box of a scene checked against its bodies (called by the loader).
#pragma once
#include "rodem/scene/scene.hpp"

namespace rodem {

/// Rod centres inside the box along its periodic axes, each periodic length at least
/// 2 x (the longest rod + skin) and 3 neighbour cells, stress output only with a box: else a
/// SceneError at the offending line.
void check_box(const Scene& s);

}  // namespace rodem
