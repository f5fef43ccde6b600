// SPDX-License-Identifier: MIT
// Stability map: for the linear and Hertz laws, sweep dt / t_c from 0.01 to 1 on (a) repeated
// elastic impacts of a sphere between two walls, (b) an elastic rod bouncing at beta = 45 deg
// between two walls, (c) a dense settled pile of rods, and the multi-contact cases (d) an elastic
// rod lying flat bouncing between two walls (every sphere touches at once) and (e) a settled pile
// of alpha = 0.9 rods (aligned neighbours touch with many sphere pairs); record the energy error
// and blow-up. t_c is the solver's shortest contact time of the scene (compound contacts
// included). Then check that the alpha = 0.9 pile settles and stays stable at the automatic dt.
// Writes OUT/stability_map.csv, OUT/stability_limits.csv and OUT/stability_auto_dt.csv.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "rodem/io/output.hpp"
#include "rodem/scene/scene_toml.hpp"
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

enum class Bouncer { sphere, rod_45deg, rod_flat };

/// (a), (b) and (d): one body between a floor and a ceiling 0.06 mm of free flight apart (an
/// impact about every 5 contact times), e = 1, no gravity.
std::string bouncer(const std::string& law, Bouncer body) {
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\nimpact_velocity = 1.0\n" + material(law, 1.0, 0.0);
    // Extent of the body along z.
    const double height = body == Bouncer::rod_45deg ? 1e-3 + 2e-3 * std::sqrt(0.5) : 1e-3;
    const double z = 0.5 * height + 0.03e-3;
    if (body == Bouncer::sphere)
        t += fmt::format("[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = [0, 0, {}]\n"
                         "velocity = [0, 0, -1.0]\n",
                         z);
    else
        t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\n"
                         "position = [0, 0, {}]\naxis = {}\nvelocity = [0, 0, -1.0]\n",
                         z, body == Bouncer::rod_45deg ? "[0.7071067811865476, 0, 0.7071067811865476]" : "[1, 0, 0]");
    return t + plane("[0, 0, 0]", "[0, 0, 1]") + plane(fmt::format("[0, 0, {}]", height + 0.06e-3), "[0, 0, -1]");
}

/// (c) and (e): 48 rods of tip-to-tip length 3 mm (5 spheres, alpha = 0.5; or 21 spheres,
/// alpha = 0.9) in 4 crossed layers dropped into an 8 mm x 8 mm box and settled.
std::string pile(const std::string& law, bool alpha09 = false) {
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\ngravity = [0, 0, -9.81]\nimpact_velocity = 0.5\n" +
                    material(law, 0.5, 0.5);
    const char* rod = alpha09 ? "spheres = 21\nspacing = 0.1e-3\n" : "spheres = 5\nspacing = 0.5e-3\n";
    for (int k = 0; k < 48; ++k) {
        const double u = (k % 2 == 0 ? -2e-3 : 2e-3), w = -3e-3 + 1.2e-3 * ((k / 2) % 6), z = 0.6e-3 + 1.2e-3 * (k / 12);
        const bool along_x = (k / 12) % 2 == 0;
        t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\n{}position = [{}, {}, {}]\naxis = [{}, {}, 0.02]\n",
                         rod, along_x ? u : w, along_x ? w : u, z + 0.1e-3, along_x ? 1 : 0, along_x ? 0 : 1);
    }
    return t + plane("[0, 0, 0]", "[0, 0, 1]") + plane("[-4e-3, 0, 0]", "[1, 0, 0]") + plane("[4e-3, 0, 0]", "[-1, 0, 0]") +
           plane("[0, -4e-3, 0]", "[0, 1, 0]") + plane("[0, 4e-3, 0]", "[0, -1, 0]");
}

double potential(const Solver<3>& s) {
    double e = 0.0;
    for (int b : s.bodies().mobile) e -= s.bodies().mass[b] * s.gravity().dot(s.bodies().x[b]);
    return e;
}

/// A settled pile's weight times one diameter [J]: the scale of its energy errors.
double pile_scale(const Solver<3>& s) {
    double scale = 0.0;
    for (int b : s.bodies().mobile) scale += s.bodies().mass[b] * 9.81 * 1e-3;
    return scale;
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
    if (dissipative) scale = pile_scale(s);
    // An elastic bouncer whose contact lasts 10 contact times is jammed between its walls: its
    // energy (measured only between contacts) would never be seen to grow.
    const long jammed = static_cast<long>(10.0 / ratio);
    long in_contact = 0;
    try {
        for (long k = 0; k < steps; ++k) {
            s.step();
            in_contact = s.n_active_contacts() > 0 ? in_contact + 1 : 0;
            if (!dissipative && in_contact > jammed) {
                o.blew_up = true;
                o.cause = "contact never ends (jammed between the walls)";
                break;
            }
            // Elastic cases: only between contacts, where no spring holds energy.
            if (s.n_active_contacts() == 0 || dissipative) {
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

/// The alpha = 0.9 pile dropped and settled at the automatic dt, then held as long again as a
/// tenth of the settling time: whether any guard fires, how still it is (kinetic energy in units
/// of M g d) and whether its energy grows while held.
struct AutoDtCheck {
    double dt = 0, dt_over_tc = 0, ke_settled = 0, gain_held = 0, ke_held_max = 0;
    long steps = 0;
    bool blew_up = false;
    std::string cause, settled_state;
};
AutoDtCheck auto_dt_check(const std::string& law, double steps_per_contact, double t_settle) {
    Scene scene = load_scene_from_string(pile(law, true), "pile_alpha09.toml");
    scene.simulation.steps_per_contact = steps_per_contact;
    Solver<3> s(scene);
    AutoDtCheck c;
    c.dt = s.dt();
    c.dt_over_tc = s.dt() / s.contact_time_min();
    const double scale = pile_scale(s);
    try {
        while (s.time() < t_settle) s.step();
        c.ke_settled = s.kinetic_energy() / scale;
        c.settled_state = s.save_state();
        const double e0 = s.kinetic_energy() + potential(s);
        for (long k = 0; s.time() < 1.1 * t_settle; ++k) {
            s.step();
            if (k % 100 != 0) continue;
            c.gain_held = std::max(c.gain_held, (s.kinetic_energy() + potential(s) - e0) / scale);
            c.ke_held_max = std::max(c.ke_held_max, s.kinetic_energy() / scale);
        }
    } catch (const SimulationError& e) {
        c.blew_up = true;
        c.cause = e.what();
    }
    c.steps = s.steps();
    return c;
}

/// The scene of a case of the map.
std::string case_scene(const std::string& law, const std::string& kase) {
    if (kase == "settled_pile") return pile(law);
    if (kase == "settled_pile_alpha09") return pile(law, true);
    return bouncer(law, kase == "sphere_impacts" ? Bouncer::sphere
                        : kase == "rod_45deg"    ? Bouncer::rod_45deg
                                                 : Bouncer::rod_flat);
}

/// One case of the map: every dt / t_c, rows appended to `map` and its limits to `limits`; the
/// piles start from `settled`.
void sweep_case(const std::string& law, const std::string& kase, const std::string& settled, std::string& map,
                std::string& limits) {
    const std::vector<double> ratios{0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0};
    const bool is_pile = kase.starts_with("settled_pile");
    if (is_pile && settled.empty()) return;  // it blew up while settling (the automatic-dt check says so)
    double largest = 0.0, limit = 0.0, auto_dt = 0.0;
    bool broken = false;
    for (double ratio : ratios) {
        Solver<3> s(load_scene_from_string(case_scene(law, kase), kase + ".toml"));
        if (is_pile) s.load_state(settled);
        limit = s.stability_limit() / s.contact_time_min();
        auto_dt = s.dt() / s.contact_time_min();
        // About 20 impacts (a, b, d); 20 contact times of the piles.
        const long steps = static_cast<long>((is_pile ? 20.0 : 120.0) / ratio);
        const Outcome o = sweep_point(s, ratio, steps, is_pile);
        map += fmt::format("{},{},{},{},{:.6e},{}\n", law, kase, ratio, steps, o.energy_error, o.blew_up ? 1 : 0);
        fmt::print("{:6s} {:20s} dt/t_c = {:5.2f}: energy error {:.3e}{}\n", law, kase, ratio, o.energy_error,
                   o.blew_up ? "  BLOW-UP: " + o.cause : "");
        if (!o.blew_up && !broken) largest = ratio;
        if (o.blew_up) broken = true;
    }
    limits += fmt::format("{},{},{},{:.4f},{:.4f}\n", law, kase, largest, limit, auto_dt);
}

}  // namespace

int main(int argc, char** argv) {
    const std::filesystem::path out = argc > 1 ? argv[1] : "results";
    std::filesystem::create_directories(out);
    const double t_settle = 0.15, t_settle_09 = 0.05;  // [s]; the alpha = 0.9 pile costs ~10x per unit time
    std::string map = "law,case,dt_over_tc,steps,energy_error,blew_up\n";
    std::string limits = "law,case,largest_stable_dt_over_tc,solver_stability_limit_over_tc,auto_dt_over_tc\n";
    std::string autodt = "law,case,steps_per_contact,dt,dt_over_tc,settle_time,steps,ke_settled_over_Mgd,"
                         "energy_gain_held_over_Mgd,ke_held_max_over_Mgd,blew_up,stable\n";
    for (const std::string law : {"linear", "hertz"}) {
        // The settled piles, shared by their sweep points: (c) at the automatic dt; (e) from the
        // automatic-dt check at the default 50 steps per contact.
        Solver<3> settle(load_scene_from_string(pile(law), "pile.toml"));
        while (settle.time() < t_settle) settle.step();
        const std::string settled = settle.save_state();
        std::string settled_09;
        for (double spc : {50.0, 20.0}) {
            const AutoDtCheck c = auto_dt_check(law, spc, t_settle_09);
            // Stable: no guard fired, the pile came to rest (kinetic energy below 5 % of M g d) and
            // gained no energy while held.
            const bool stable = !c.blew_up && c.ke_settled < 0.05 && c.gain_held < 1e-3;
            autodt += fmt::format("{},settled_pile_alpha09,{},{:.6e},{:.4f},{},{},{:.4e},{:.4e},{:.4e},{},{}\n", law,
                                  spc, c.dt, c.dt_over_tc, t_settle_09, c.steps, c.ke_settled, c.gain_held,
                                  c.ke_held_max, c.blew_up ? 1 : 0, stable ? 1 : 0);
            fmt::print("{:6s} settled_pile_alpha09 at the automatic dt, {} steps per contact (dt = {:.3e} s): kinetic "
                       "energy {:.2e} M g d after {} s, energy gain {:.2e} M g d while held: {}{}\n",
                       law, spc, c.dt, c.ke_settled, t_settle_09, c.gain_held, stable ? "stable" : "NOT STABLE",
                       c.blew_up ? " (" + c.cause + ")" : "");
            if (spc == 50.0) settled_09 = c.settled_state;
        }
        for (const std::string kase :
             {"sphere_impacts", "rod_45deg", "settled_pile", "flat_landing", "settled_pile_alpha09"})
            sweep_case(law, kase, kase == "settled_pile" ? settled : settled_09, map, limits);
    }
    write_file_atomic(out / "stability_map.csv", map);
    write_file_atomic(out / "stability_limits.csv", limits);
    write_file_atomic(out / "stability_auto_dt.csv", autodt);
    fmt::print("wrote {}/stability_map.csv, stability_limits.csv, stability_auto_dt.csv\n", out.string());
    return 0;
}
