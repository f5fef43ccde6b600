// SPDX-License-Identifier: MIT
// shear: the cost per sphere-step of a periodic Lees-Edwards shear box of spheres against the
// packed 3D hopper bed of bench_hopper (bench/hopper_scene.hpp), the same number of spheres,
// the hopper's material and diameter, timed blocks alternating in this process.
//
// The hopper bed settles under gravity (untimed, as bench_hopper: coarse steps, until the mean
// KE per rod < settle_ke m g d). The shear box: spheres on a cubic lattice (pitch 1.05 d) in a
// periodic box, sheared at constant pressure `pressure` [Pa] at the inertial number `inertial`
// for `warm` inertial times (untimed; 20: a strain of 2 at I = 0.1, past the start-up), then timed. Every timed block starts from its case's
// saved state; `repeats` rounds of (hopper, shear, shear at constant volume) x (1..threads
// threads). The constant-volume case is the warmed box without the pressure control (which
// sums the contact stress and rescales the box every step).
// Reports ns per sphere-step (medians of the blocks) and the ratio shear / hopper per thread count.
//
//   bench_shear spheres=10000 repeats=3 threads=2 csv=results/bench/shear.csv
#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "common.hpp"
#include "hopper_scene.hpp"
#include "rodem/stress.hpp"

using namespace rodem;
using bench::median;
using bench::set_threads;

namespace {

/// The scene of the shear box: n^3 spheres of the hopper's first material and rod diameter.
Scene shear_scene(const Scene& hopper, double d, long spheres, double pressure, double inertial) {
    const int n = std::max(3, static_cast<int>(std::lround(std::cbrt(static_cast<double>(spheres)))));
    const double pitch = 1.05 * d, L = n * pitch;
    const auto& m = hopper.materials.front();
    const double gamma = inertial / (d * std::sqrt(m.density / pressure));
    std::string t = fmt::format(
        "[simulation]\ndimension = 3\nduration = 1.0\nsteps_per_contact = {}\nperiodic = [true, true, true]\n"
        "box_min = [0.0, 0.0, 0.0]\nbox_max = [{L:.17g}, {L:.17g}, {L:.17g}]\nshear_rate = {:.17g}\npressure = {:.17g}\n"
        "[[material]]\nname = \"m\"\ndensity = {:.17g}\nstiffness = {:.17g}\nrestitution = {:.17g}\nfriction = {:.17g}\n",
        hopper.simulation.steps_per_contact, gamma, pressure, m.density, m.stiffness, m.restitution, m.friction,
        fmt::arg("L", L));
    Rng rng(11);
    for (int k = 0; k < n * n * n; ++k) {
        const double x = (k % n + 0.5) * pitch, y = ((k / n) % n + 0.5) * pitch, z = (k / (n * n) + 0.5) * pitch;
        // (lab-frame velocities: the shear profile plus a small random part)
        const double vx = 0.01 * (rng.uniform() - 0.5), vy = 0.01 * (rng.uniform() - 0.5), vz = 0.01 * (rng.uniform() - 0.5);
        t += fmt::format("[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = {:.17g}\nposition = [{:.17g}, "
                         "{:.17g}, {:.17g}]\nvelocity = [{:.17g}, {:.6g}, {:.6g}]\n",
                         d, x, y, z, gamma * (z - 0.5 * L) + vx, vy, vz);
    }
    return load_scene_from_string(t, "shear_box.toml");
}

struct Case {
    std::string name;
    std::unique_ptr<Solver<3>> solver;
    std::string start;
    std::vector<std::vector<double>> ns;  ///< per thread count: ns per sphere-step of each block
    long steps = 0;
    double builds = 0.0;  ///< neighbour builds per 1000 steps in the last block
};

// The hopper bed settles on coarser steps, to the same settle_ke as bench_hopper's beds (0.003
// m g d: see bench/hopper.cpp), then carries on at the scene's dt.
Case hopper_case(const bench::HopperBed& bed, double d, double settle, double settle_ke) {
    Case c;
    c.name = "hopper";
    c.solver = std::make_unique<Solver<3>>(bed.scene);
    Scene coarse = bed.scene;
    coarse.simulation.time_step = 0.0;
    coarse.simulation.steps_per_contact = std::min(10.0, bed.scene.simulation.steps_per_contact);
    Solver<3> settler(coarse);
    const auto& B = settler.bodies();
    const double mgd = B.mass[0] * 9.81 * d;
    const double t0 = bench::now_s();
    for (long i = 0; settler.time() < settle; ++i) {
        if (settler.time() > 0.01 && i % 50 == 0 && settler.kinetic_energy() / (B.n_bodies() * mgd) < settle_ke) break;
        settler.step();
    }
    const double dt = c.solver->dt();
    c.solver->load_state(settler.save_state());
    c.solver->set_time_step(dt);
    fmt::print("hopper: {} rods, {} spheres, settled {:.3g} s in {:.1f} s wall, dt = {:.4g} s\n", B.n_bodies(),
               B.n_spheres(), settler.time(), bench::now_s() - t0, dt);
    return c;
}

/// The shear box warmed for `warm` inertial times t_i [s] on max_threads threads.
Case shear_case(Scene scene, double t_i, double warm, int max_threads) {
    Case c;
    c.name = "shear";
    c.solver = std::make_unique<Solver<3>>(scene);
    Solver<3>& s = *c.solver;
    const double t0 = bench::now_s();
    set_threads(max_threads);
    while (s.time() < warm * t_i) s.step();
    s.virial_every = 1;
    s.step();
    const auto st = box_stress(s);
    fmt::print("shear: {} spheres, warmed {:.3g} s ({:g} inertial times) in {:.1f} s wall, dt = {:.4g} s: p = {:.4g} "
               "Pa, mu = {:.3f}, I = {:.3g}, phi = {:.3f}, {:.3g} active contacts per sphere\n",
               s.bodies().n_spheres(), s.time(), warm, bench::now_s() - t0, s.dt(), st.pressure, st.mu,
               st.inertial_number, st.packing_fraction, double(s.n_active_contacts()) / s.bodies().n_spheres());
    s.virial_every = 0;
    return c;
}

/// The warmed shear state without the pressure control, in the box the control left: a scene of
/// that box loads it.
Case constant_volume_case(Scene cv, const Case& shear) {
    Case c;
    c.name = "shear_constant_volume";
    cv.simulation.box_max[2] = shear.solver->periodic().hi[2];
    cv.simulation.pressure = 0.0;
    for (auto& r : cv.rods) r.position[2] = std::min(r.position[2], 0.999 * cv.simulation.box_max[2]);
    c.solver = std::make_unique<Solver<3>>(cv);
    c.solver->load_state(shear.solver->save_state());
    return c;
}

/// Each case's block: about block_s seconds on one thread, from its saved state.
void choose_blocks(std::vector<Case>& cases, double block_s, int max_threads) {
    for (auto& c : cases) {
        c.start = c.solver->save_state();
        c.ns.resize(max_threads + 1);
        set_threads(1);
        const double t0 = bench::now_s();
        long n = 0;
        while (bench::now_s() - t0 < 0.1 * block_s || n < 20) c.solver->step(), ++n;
        c.steps = std::max(20L, static_cast<long>(block_s * n / (bench::now_s() - t0)));
    }
}

void time_blocks(std::vector<Case>& cases, int repeats, int max_threads) {
    for (int r = 0; r < repeats; ++r)
        for (int th = 1; th <= max_threads; ++th)
            for (auto& c : cases) {
                c.solver->load_state(c.start);
                set_threads(th);
                const long b0 = c.solver->neighbors().n_builds;
                const double t0 = bench::now_s();
                for (long i = 0; i < c.steps; ++i) c.solver->step();
                const double wall = bench::now_s() - t0;
                c.ns[th].push_back(1e9 * wall / (static_cast<double>(c.steps) * c.solver->bodies().n_spheres()));
                c.builds = 1000.0 * static_cast<double>(c.solver->neighbors().n_builds - b0) / static_cast<double>(c.steps);
            }
    for (auto& c : cases) {  // the state each case's last block left: its pressure and contacts
        c.solver->virial_every = 1;
        c.solver->step();
        const auto st = box_stress(*c.solver);
        if (c.name != "hopper")
            fmt::print("{} after its last block: p = {:.4g} Pa, mu = {:.3f}, phi = {:.3f}, {:.3g} active contacts per sphere\n",
                       c.name, st.pressure, st.mu, st.packing_fraction,
                       double(c.solver->n_active_contacts()) / c.solver->bodies().n_spheres());
    }
}

std::string rows_csv(const std::vector<Case>& cases, int repeats, int max_threads) {
    std::string rows =
        "case,threads,spheres,steps,repeats,ns_per_sphere_step,active_contacts_per_sphere,ns_per_contact_step,"
        "builds_per_1000_steps,ratio_to_hopper\n";
    for (int th = 1; th <= max_threads; ++th) {
        const double hop = median(cases[0].ns[th]);
        for (const auto& c : cases) {
            const double ns = median(c.ns[th]);
            const auto& B = c.solver->bodies();
            const double contacts = double(c.solver->n_active_contacts()) / B.n_spheres();
            rows += fmt::format("{},{},{},{},{},{:.4g},{:.3f},{:.4g},{:.3g},{:.3f}\n", c.name, th, B.n_spheres(), c.steps,
                                repeats, ns, contacts, ns / contacts, c.builds, ns / hop);
            fmt::print("RESULT case={} threads={} ns_per_sphere_step={:.4g} ratio_to_hopper={:.3f}\n", c.name, th, ns,
                       ns / hop);
        }
    }
    return rows;
}

}  // namespace

int main(int argc, char** argv) try {
    const bench::Args args(argc, argv);
    const long spheres = args.integer("spheres", 10000);
    const int repeats = static_cast<int>(args.integer("repeats", 3));
    const int max_threads = static_cast<int>(args.integer("threads", 2));
    const double block_s = args.num("block_s", 1.0);
    const double settle = args.num("settle", 0.08), settle_ke = args.num("settle_ke", 0.003);
    const double pressure = args.num("pressure", 200.0), inertial = args.num("inertial", 0.1);
    const double warm = args.num("warm", 20.0);  // inertial times: a strain of 2 at I = 0.1
    const std::string csv = args.str("csv", "");

    bench::HopperOptions opt;
    opt.spheres = spheres;
    const bench::HopperBed bed = bench::make_hopper_bed(opt);
    const double d = bed.scene.expected_rods.front().diameter;
    const double t_i = d * std::sqrt(bed.scene.materials.front().density / pressure);
    const Scene box = shear_scene(bed.scene, d, spheres, pressure, inertial);
    std::vector<Case> cases;
    cases.push_back(hopper_case(bed, d, settle, settle_ke));
    cases.push_back(shear_case(box, t_i, warm, max_threads));
    cases.push_back(constant_volume_case(box, cases[1]));
    choose_blocks(cases, block_s, max_threads);
    time_blocks(cases, repeats, max_threads);
    const std::string rows = rows_csv(cases, repeats, max_threads);
    if (!csv.empty()) bench::write_whole(csv, rows);
    return 0;
} catch (const std::exception& e) {
    fmt::print(stderr, "bench_shear: {}\n", e.what());
    return 1;
}
