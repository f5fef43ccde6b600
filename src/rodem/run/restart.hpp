// SPDX-License-Identifier: MIT
// The restart contract. A checkpoint fixes everything that made the state it holds: the bodies,
// materials and contact laws, gravity, the time step and what sets it, the walls, the sources and
// the sink. A restart may change only the duration, the [output] keys, and remove_at of the walls
// not yet removed at the checkpoint's time (to a later time). The fixed part of the scene is
// stored in the checkpoint as text, one `key = value` line per key, and its checksum is the
// digest compared first.
#pragma once
#include <string>

#include "rodem/scene/scene.hpp"

namespace rodem {

/// The fixed part of `scene` for a checkpoint at time t [s].
std::string fixed_scene_text(const Scene& scene, double t);

/// The keys whose lines differ between two fixed_scene_text() results, each as
/// `key (checkpoint: A, scene: B)`, joined by "; ", or "" when equal.
std::string fixed_scene_differences(const std::string& checkpoint, const std::string& scene);

}  // namespace rodem
