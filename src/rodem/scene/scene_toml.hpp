// SPDX-License-Identifier: MIT
// Loading a Scene from TOML: every key is checked (type, range, vector length for the dimension),
// unknown keys are errors, and each error reads `file:line: key: problem` (SceneError).
// scene_keys() is the loader's own table of the keys it knows: it rejects any other key, and
// docs/scenes.md is generated from it (`rodem keys --markdown`).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rodem/scene/scene.hpp"

namespace rodem {

/// Parse and validate a scene file. Each override is `path=value` with a TOML value, e.g.
/// `simulation.duration=0.1` or `rod.0.velocity=[0, 0, -2]` (array tables by index); it replaces
/// or adds that key before validation.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
/// The same from text; `path` is used in messages only.
Scene load_scene_from_string(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides = {});

/// Largest scene file read [bytes].
inline constexpr std::uintmax_t scene_max_bytes = std::uintmax_t{64} << 20;

/// `message` (a SceneError's, `path:LINE: key: problem`) with a key that came from an override
/// (which has no line in the file: LINE 0; or one it replaced) reported as `--set KEY=VALUE: key:
/// problem`; one of no line and no override (a table missing) as `path: key: problem`.
std::string override_message(const std::string& message, const std::string& path,
                             const std::vector<std::string>& overrides);

/// One key a scene file may hold.
struct SceneKey {
    std::string_view table;    ///< "simulation", "output" (tables), "material", "rod", "source", "wall" (arrays of tables)
    std::string_view name;
    std::string_view type;     ///< as written in TOML: integer, number, string, boolean, array ...
    std::string_view unit;     ///< SI unit, "" for none
    std::string_view range;    ///< allowed values, "" for any
    std::string_view fallback; ///< the default when absent, or "required"
    std::string_view meaning;
};

/// Every key the loader reads, grouped by table in the order of docs/scenes.md.
const std::vector<SceneKey>& scene_keys();
/// Whether `table` lists `name` (the loader accepts no other key).
bool is_scene_key(std::string_view table, std::string_view name);
/// docs/scenes.md, generated from scene_keys().
std::string scene_keys_markdown();

}  // namespace rodem
