// SPDX-License-Identifier: MIT
// Stability map (issue 5): for the linear and Hertz laws, sweep dt / t_c from 0.01 to 1 on
// (a) repeated elastic impacts of a sphere between two walls, (b) an elastic rod bouncing at
// beta = 45 deg between two walls, (c) a dense settled pile of rods; record the energy error and
// blow-up. t_c is the solver's shortest contact time of the scene. Writes
// OUT/stability_map.csv and OUT/stability_limits.csv.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "rodem/io/output.hpp"
#include "rodem/scene_toml.hpp"
#include "rodem/solver.hpp"

using namespace rodem;

namespace {

std::string material(const std::string& law, double e, double mu) {
    std::string m = "[[material]]\nname = \"m\"\ndensity = 2500.0\nrestitution = " + std::to_string(e) +
                    "\nfriction = " + std::to_string(mu) + "\n";
    return m + (law == "linear" ? "stiffness = 2.0e5\n" : "contact = \"hertz\"\nyoungs_modulus = 1.0e7\npoisson_ratio = 0.3\n");
}

std::string plane(const std::string& point, const std::string& normal) {
    return "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + point + "\nnormal = " + normal + "\n";
}

/// (a) and (b): one body between a floor and a ceiling 0.06 mm of free flight apart (an impact
/// about every 5 contact times), e = 1, no gravity.
std::string bouncer(const std::string& law, bool rod) {
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\nimpact_velocity = 1.0\n" + material(law, 1.0, 0.0);
    const double height = rod ? 1e-3 + 2e-3 * std::sqrt(0.5) : 1e-3;  // extent of the body along z
    if (rod)
        t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\n"
                         "position = [0, 0, {}]\naxis = [0.7071067811865476, 0, 0.7071067811865476]\nvelocity = [0, 0, -1.0]\n",
                         0.5 * height + 0.03e-3);
    else
        t += fmt::format("[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = [0, 0, {}]\n"
                         "velocity = [0, 0, -1.0]\n",
                         0.5 * height + 0.03e-3);
    return t + plane("[0, 0, 0]", "[0, 0, 1]") + plane(fmt::format("[0, 0, {}]", height + 0.06e-3), "[0, 0, -1]");
}

/// (c): 48 rods in 4 crossed layers dropped into an 8 mm x 8 mm box and settled.
std::string pile(const std::string& law) {
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\ngravity = [0, 0, -9.81]\nimpact_velocity = 0.5\n" +
                    material(law, 0.5, 0.5);
    for (int k = 0; k < 48; ++k) {
        const double u = (k % 2 == 0 ? -2e-3 : 2e-3), w = -3e-3 + 1.2e-3 * ((k / 2) % 6), z = 0.6e-3 + 1.2e-3 * (k / 12);
        const bool along_x = (k / 12) % 2 == 0;
        t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\n"
                         "position = [{}, {}, {}]\naxis = [{}, {}, 0.02]\n",
                         along_x ? u : w, along_x ? w : u, z + 0.1e-3, along_x ? 1 : 0, along_x ? 0 : 1);
    }
    return t + plane("[0, 0, 0]", "[0, 0, 1]") + plane("[-4e-3, 0, 0]", "[1, 0, 0]") + plane("[4e-3, 0, 0]", "[-1, 0, 0]") +
           plane("[0, -4e-3, 0]", "[0, 1, 0]") + plane("[0, 4e-3, 0]", "[0, -1, 0]");
}

double potential(const Solver<3>& s) {
    double e = 0.0;
    for (int b : s.bodies().mobile) e -= s.bodies().mass[b] * s.gravity().dot(s.bodies().x[b]);
    return e;
}

struct Outcome {
    double energy_error = 0.0;  ///< relative (a, b) or in units of M g d (c)
    bool blew_up = false;
    std::string cause;
};

/// Runs `solver` for `steps` at dt = ratio * t_c and measures the energy drift.
Outcome sweep_point(Solver<3>& s, double ratio, long steps, bool dissipative) {
    Outcome o;
    s.set_time_step(ratio * s.contact_time_min());
    s.overlap_limit = 0.5;
    const double e0 = s.kinetic_energy() + potential(s);
    double scale = std::abs(e0);
    if (dissipative) {
        scale = 0.0;
        for (int b : s.bodies().mobile) scale += s.bodies().mass[b] * 9.81 * 1e-3;
    }
    try {
        for (long k = 0; k < steps; ++k) {
            s.step();
            if (s.n_active_contacts() == 0 || dissipative || k + 1 == steps) {
                const double err = (s.kinetic_energy() + potential(s) - e0) / scale;
                // Dissipative pile: only a gain counts; elastic: either sign.
                o.energy_error = std::max(o.energy_error, dissipative ? err : std::abs(err));
            }
            if (o.energy_error > 1.0) {
                o.blew_up = true;
                o.cause = "energy grew past its scale";
                break;
            }
        }
    } catch (const SimulationError& e) {
        o.blew_up = true;
        o.cause = e.what();
    }
    return o;
}

}  // namespace

int main(int argc, char** argv) {
    const std::filesystem::path out = argc > 1 ? argv[1] : "results";
    std::filesystem::create_directories(out);
    const std::vector<double> ratios{0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0};
    std::string map = "law,case,dt_over_tc,steps,energy_error,blew_up\n";
    std::string limits = "law,case,largest_stable_dt_over_tc,solver_stability_limit_over_tc,auto_dt_over_tc\n";
    for (const std::string law : {"linear", "hertz"}) {
        // The settled pile, shared by its sweep points.
        Solver<3> settle(load_scene_from_string(pile(law), "pile.toml"));
        while (settle.time() < 0.15) settle.step();
        const std::string settled = settle.save_state();
        for (const std::string kase : {"sphere_impacts", "rod_45deg", "settled_pile"}) {
            double largest = 0.0;
            bool broken = false;
            double limit = 0.0, auto_dt = 0.0;
            for (double ratio : ratios) {
                const bool is_pile = kase == "settled_pile";
                Solver<3> s(load_scene_from_string(is_pile ? pile(law) : bouncer(law, kase == "rod_45deg"), kase + ".toml"));
                if (is_pile) s.load_state(settled);
                limit = s.stability_limit() / s.contact_time_min();
                auto_dt = s.dt() / s.contact_time_min();
                // About 20 impacts (a, b); 20 contact times of the pile.
                const long steps = static_cast<long>((is_pile ? 20.0 : 120.0) / ratio);
                const Outcome o = sweep_point(s, ratio, steps, is_pile);
                map += fmt::format("{},{},{},{},{:.6e},{}\n", law, kase, ratio, steps, o.energy_error, o.blew_up ? 1 : 0);
                fmt::print("{:6s} {:15s} dt/t_c = {:5.2f}: energy error {:.3e}{}\n", law, kase, ratio, o.energy_error,
                           o.blew_up ? "  BLOW-UP: " + o.cause : "");
                if (!o.blew_up && !broken) largest = ratio;
                if (o.blew_up) broken = true;
            }
            limits += fmt::format("{},{},{},{:.4f},{:.4f}\n", law, kase, largest, limit, auto_dt);
        }
    }
    write_file_atomic(out / "stability_map.csv", map);
    write_file_atomic(out / "stability_limits.csv", limits);
    fmt::print("wrote {}/stability_map.csv, stability_limits.csv\n", out.string());
    return 0;
}
