// SPDX-License-Identifier: MIT
// libFuzzer target for the checkpoint loader past its checksums: any input is taken as the
// solver's state bytes of a small 3D pile (what a hand-made checkpoint with valid checksums
// holds). check_state() refuses it, or the solver loads it and steps on; nothing may crash,
// leak or hang. With RODEM_FUZZ_SEED=FILE it first writes a real state there (the seed corpus).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "rodem/io/checkpoint.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

namespace {
const char* scene_text = R"([simulation]
dimension = 3
duration = 1.0
gravity = [0.0, 0.0, -9.81]
[[material]]
name = "m"
density = 2500.0
stiffness = 2.0e5
restitution = 0.5
friction = 0.5
[[rod]]
material = "m"
diameter = 1e-3
spheres = 3
spacing = 0.5e-3
position = [0.0, 0.0, 0.55e-3]
axis = [1.0, 0.0, 0.0]
[[rod]]
material = "m"
model = "spherocylinder"
diameter = 1e-3
length = 1e-3
position = [0.3e-3, 0.0, 1.6e-3]
axis = [1.0, 0.0, 0.2]
[[wall]]
type = "plane"
material = "m"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
)";
std::unique_ptr<rodem::Scene> scene;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    scene = std::make_unique<rodem::Scene>(rodem::load_scene_from_string(scene_text, "fuzz.toml"));
    if (const char* seed = std::getenv("RODEM_FUZZ_SEED")) {
        rodem::Solver<3> s(*scene);
        for (int k = 0; k < 2000; ++k) s.step();
        std::ofstream(seed, std::ios::binary) << s.save_state();
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    rodem::StateFacts facts;
    if (!rodem::check_state<3>(bytes, static_cast<int>(scene->materials.size()), static_cast<int>(scene->walls.size()),
                               facts)
             .empty())
        return 0;
    rodem::Solver<3> s(*scene);
    // As a restart does: the scene fixes the time step and gravity.
    if (facts.dt != s.dt() || facts.gravity[0] != s.gravity()[0] || facts.gravity[1] != s.gravity()[1] ||
        facts.gravity[2] != s.gravity()[2])
        return 0;
    // What the checks let through, the solver's own load may still refuse (a restart then exits
    // with code 2: src/rodem/run/run_state.cpp); it must not crash.
    try {
        s.load_state(bytes);
    } catch (const std::runtime_error&) {
        return 0;
    }
    try {
        for (int k = 0; k < 20; ++k) s.step();
    } catch (const rodem::SimulationError&) {
    }
    return 0;
}
