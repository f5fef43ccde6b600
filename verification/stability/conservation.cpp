// SPDX-License-Identifier: MIT
// Conservation: frictionless e = 1 rods (3D, rotating) in a closed box for STEPS steps
// (default 1e6): the total energy error, sampled between contacts (at least one sample per
// 20 000 steps), must stay bounded (no drift) and below 1e-4 relative; two spinning rods colliding
// in free space exchange angular momentum and conserve the total to 1e-9 relative (round-off).
// Writes OUT/conservation.csv (energy error vs step) and prints the verdict; exit 1 on failure.
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "rodem/io/output.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

using namespace rodem;

int main(int argc, char** argv) {
    const std::filesystem::path out = argc > 1 ? argv[1] : "results";
    const long steps = argc > 2 ? std::atol(argv[2]) : 1000000;
    std::filesystem::create_directories(out);
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\n[[material]]\nname = \"m\"\ndensity = 2500.0\n"
                    "stiffness = 2.0e5\nrestitution = 1.0\n";
    // Six rods of 5 spheres with different spins in a 10 mm box (six plane walls).
    for (int k = 0; k < 6; ++k)
        t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\n"
                         "position = [{}, {}, {}]\naxis = [1, {}, {}]\nvelocity = [{}, {}, {}]\n"
                         "angular_velocity = [{}, {}, {}]\n",
                         0.4e-3 * (k % 2), -3e-3 + 3e-3 * (k % 3), k < 3 ? -2.5e-3 : 2.5e-3, 0.02 * k, 0.1,
                         0.3 - 0.1 * k, 0.2, -0.25 + 0.1 * k, 10.0 * k, -20.0, 5.0 + k);
    for (int a = 0; a < 3; ++a)
        for (int sgn : {-1, 1}) {
            std::array<double, 3> pt{0, 0, 0}, nm{0, 0, 0};
            pt[a] = sgn * 5e-3;
            nm[a] = -sgn;
            t += fmt::format("[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = [{}, {}, {}]\nnormal = [{}, {}, {}]\n",
                             pt[0], pt[1], pt[2], nm[0], nm[1], nm[2]);
        }
    Solver<3> box(load_scene_from_string(t, "box.toml"));
    const double e0 = box.kinetic_energy();
    std::string csv = "step,t,energy_error\n";
    double worst = 0.0, first_half = 0.0, second_half = 0.0;
    long samples = 0;
    for (long k = 1; k <= steps; ++k) {
        box.step();
        // Kinetic energy is the total only when no spring is loaded: sample between contacts.
        if (k % 1000 == 0 && box.n_active_contacts() == 0) {
            const double err = (box.kinetic_energy() - e0) / e0;
            worst = std::max(worst, std::abs(err));
            (k <= steps / 2 ? first_half : second_half) = std::max(k <= steps / 2 ? first_half : second_half, std::abs(err));
            csv += fmt::format("{},{:.9e},{:.6e}\n", k, box.time(), err);
            ++samples;
        }
    }
    // Two spinning rods colliding in free space: normal sphere forces act along the line of the
    // centres, so the total angular momentum about the origin is conserved through the impact,
    // while each rod's own changes (the check needs the impact to have happened).
    Solver<3> pair(load_scene_from_string(
        "[simulation]\ndimension = 3\nduration = 1.0\n[[material]]\nname = \"m\"\ndensity = 2500.0\n"
        "stiffness = 2.0e5\nrestitution = 1.0\n"
        "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = [-2e-3, 0, 0]\n"
        "axis = [0.1, 1, 0.2]\nvelocity = [0.5, 0, 0]\nangular_velocity = [30.0, -20.0, 40.0]\n"
        "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = [2e-3, 0.9e-3, 0.8e-3]\n"
        "axis = [0, 0.3, 1]\nvelocity = [-0.5, 0, 0]\nangular_velocity = [-10.0, 50.0, 5.0]\n",
        "pair.toml"));
    const Eigen::Vector3d l0 = pair.angular_momentum();
    const Eigen::Vector3d own0 = pair.bodies().l[0];
    long impacts = 0;
    bool touching = false;
    for (long k = 0; k < steps; ++k) {
        pair.step();
        const bool now = pair.n_active_contacts() > 0;
        impacts += now && !touching;
        touching = now;
    }
    const double l_err = (pair.angular_momentum() - l0).norm() / l0.norm();
    const double exchanged = (pair.bodies().l[0] - own0).norm() / own0.norm();
    write_file_atomic(out / "conservation.csv", csv);
    // Drift: the error of the second half grows well past that of the first (errors of a few
    // impacts below 1e-6 are round-off-sized and do not count).
    const bool bounded = second_half <= 2.0 * first_half + 1e-6;
    fmt::print("conservation: {} steps ({}); worst relative energy error {:.3e} over {} samples between "
               "contacts (first half {:.3e}, second half {:.3e}: {}); colliding rods: {} impact(s), each rod's "
               "angular momentum changed by {:.3g}, the total by {:.3e}\n",
               steps, "6 rods in a closed box", worst, samples, first_half, second_half, bounded ? "no drift" : "DRIFT",
               impacts, exchanged, l_err);
    // Enough samples to see a drift, and an impact that exchanged angular momentum.
    const bool sampled = samples >= std::max(10L, steps / 20000);
    const bool ok = sampled && worst < 1e-4 && bounded && impacts >= 1 && exchanged > 0.01 &&
                    l_err < 1e-9 * std::max(1.0, steps / 1e6);
    fmt::print("conservation: {}\n", ok ? "PASS" : "FAIL");
    return ok ? 0 : 1;
}
