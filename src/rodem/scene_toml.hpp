// SPDX-License-Identifier: MIT
// Loading a Scene from TOML: every key is checked (type, range, vector length for the dimension),
// unknown keys are errors, and each error reads `file:line: key: problem` (SceneError).
#pragma once
#include <string>
#include <vector>

#include "rodem/scene.hpp"

namespace rodem {

/// Parse and validate a scene file. Each override is `path=value` with a TOML value, e.g.
/// `simulation.duration=0.1` or `rod.0.velocity=[0, 0, -2]` (array tables by index); it replaces
/// or adds that key before validation.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
/// The same from text; `path` is used in messages only.
Scene load_scene_from_string(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides = {});

}  // namespace rodem
