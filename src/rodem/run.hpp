// SPDX-License-Identifier: MIT
// run(): load-free entry that runs a validated scene to its duration and writes the outputs
// (final_state.csv, bodies.csv, summary.json). Used by the command line and the tests.
#pragma once
#include <string>

#include "rodem/scene.hpp"

namespace rodem {

struct RunOptions {
    std::string out_dir;  ///< overrides [output] directory when not empty
    bool quiet = false;
};

struct RunReport {
    long steps = 0;
    double time_step = 0.0;
    double wall_seconds = 0.0;
    std::string out_dir;
};

RunReport run(const Scene& scene, const RunOptions& options);

}  // namespace rodem
