// SPDX-License-Identifier: MIT
// Drop-and-bounce through the installed library: load a scene, step until the rod has left the
// wall, print its rebound velocity.   usage: drop_bounce SCENE.toml
#include <cstdio>

#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

int main(int argc, char** argv) {
    if (argc != 2) return 2;
    rodem::Solver<3> solver(rodem::load_scene(argv[1]));
    bool touched = false;
    while (!(touched && solver.n_active_contacts() == 0) && solver.steps() < 1000000) {
        solver.step();
        touched = touched || solver.n_active_contacts() > 0;
    }
    std::printf("rebound velocity %.6f m/s after %ld steps\n", solver.bodies().v[0].z(), solver.steps());
    return touched ? 0 : 1;
}
