// SPDX-License-Identifier: MIT
// libFuzzer target for the scene loader: any input either loads or raises SceneError; nothing
// else may escape, crash, leak or hang.
#include <cstddef>
#include <cstdint>
#include <string>

#include "rodem/scene/scene_toml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)rodem::load_scene_from_string(text, "fuzz.toml");
    } catch (const rodem::SceneError&) {
    }
    return 0;
}
