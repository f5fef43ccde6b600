// SPDX-License-Identifier: MIT
// scaling: a bed of superposed rods (d = 1 mm, N = 11, s = 0.5 mm; the rod silo's material:
// Hertz E = 1e7 Pa, nu = 0.3, e = 0.5, mu = 0.5, density 2500, dt = 5e-6 s) in a square box,
// settling under gravity, at a given number of spheres. The rods start as a jittered dense
// "log pile" (layers alternately along x and y, 0.02 mm gaps), run `warmup` steps so the bed
// is loaded and in contact everywhere, then `repeats` timed blocks of `steps` steps, alternating
// 1 and 2 threads inside the one process, each block from the state after the warm-up (saved
// and restored: the same work for every block; the blocks' final states are checked equal).
// Reports sphere-steps/s, rod-steps/s and ns per sphere-step (medians).
//
//   bench_scaling spheres=10000 steps=1000 warmup=400 repeats=3 csv=results/bench/scaling.csv
//   (block_contacts=N: contacts per force block, Solver::block_contacts; 1024-8192 gave 2T/1T
//   1.54-1.63x on the 1e4 bed, no trend)
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "common.hpp"
#include "rodem/run/insert.hpp"
#include "rodem/solver.hpp"

using namespace rodem;
using bench::median;
using bench::set_threads;

namespace {

constexpr double d = 1e-3, s = 0.5e-3;  // sphere diameter and spacing [m]
constexpr int N = 11;                    // spheres per rod

/// The bed: its scene (a square box of k rod lengths, W wide [m]) and its rod count.
struct Bed {
    Scene scene;
    long n_rods = 0;
    double W = 0.0;
};

/// The silo's material and step; the box's floor and four sides.
void bed_setup(Scene& scene, double W) {
    scene.path = "bench_scaling";
    auto& sim = scene.simulation;
    sim.dimension = 3;
    sim.time_step = 5e-6;
    sim.gravity = {0, 0, -9.81};
    // The silo's dt, as LIGGGHTS runs it: 0.083 of the stiffest compound contact (rods side by
    // side), just above rodem's Hertz refusal limit of 0.08 of it (docs/model.md), as the silo
    // benchmark runs with --allow-unstable.
    scene.allow_unstable = true;
    MaterialSpec mat;
    mat.name = "rod";
    mat.density = 2500;
    mat.contact = "hertz";
    mat.youngs_modulus = 1e7;
    mat.poisson_ratio = 0.3;
    mat.restitution = 0.5;
    mat.friction = 0.5;
    mat.damping_mass = DampingMassKind::body;
    scene.materials.push_back(mat);
    auto plane = [&](Vec3 p, Vec3 n) {
        WallSpec w;
        w.type = WallKind::plane;
        w.point = p, w.normal = n;
        scene.walls.push_back(w);
    };
    plane({0, 0, 0}, {0, 0, 1});
    plane({0, 0, 0}, {1, 0, 0});
    plane({W, 0, 0}, {-1, 0, 0});
    plane({0, 0, 0}, {0, 1, 0});
    plane({0, W, 0}, {0, -1, 0});
}

/// A rod of the model (the same length whatever the model), centred at p along `axis`.
RodSpec rod_of(const std::string& model_name, const Vec3& p, const Vec3& axis) {
    RodSpec r;
    r.material = 0;
    r.diameter = d;
    r.spheres = N;
    r.spacing = s;
    if (model_name == "bumpy") {
        r.model = RodModel::bumpy;  // same length: N' spheres at s = d
        r.spheres = static_cast<int>(std::lround((N - 1) * s / d)) + 1;
        r.spacing = d;
    } else if (model_name == "spherocylinder") {
        r.model = RodModel::spherocylinder;
        r.spheres = 1;
        r.length = (N - 1) * s;
    } else {
        r.model = RodModel::superposed;
    }
    r.position = p;
    r.axis = axis;
    return r;
}

/// About `target` spheres of rods as a jittered log pile: layers alternately along x and y.
Bed make_bed(long target, const std::string& model_name) {
    const double len = (N - 1) * s + d;  // end to end
    const double pitch = d + 0.02e-3;    // rows and layers
    const double seg = len + 0.1e-3;     // rods along a row
    Bed bed;
    bed.n_rods = std::max(1L, std::lround(static_cast<double>(target) / N));
    // Square box of k rod lengths; about as many layers as the box is wide in rods.
    int k = 1;
    while (static_cast<double>(k * k) * (seg / pitch) * (k * seg / pitch) < static_cast<double>(bed.n_rods)) ++k;
    bed.W = k * seg;
    const int rows = static_cast<int>(std::floor(bed.W / pitch));
    bed_setup(bed.scene, bed.W);
    Rng rng(7);
    long placed = 0;
    for (int layer = 0; placed < bed.n_rods; ++layer) {
        const bool along_x = layer % 2 == 0;
        for (int row = 0; row < rows && placed < bed.n_rods; ++row)
            for (int c = 0; c < k && placed < bed.n_rods; ++c, ++placed) {
                const double along = (c + 0.5) * seg, across = (row + 0.5) * pitch + 0.5 * (bed.W - rows * pitch);
                const double ang = (rng.uniform() - 0.5) * 0.01;  // +-0.3 deg in the plane
                const double jit = (rng.uniform() - 0.5) * 0.01e-3;
                const double z = 0.5 * d + 0.01e-3 + layer * pitch;
                bed.scene.rods.push_back(along_x ? rod_of(model_name, {along + jit, across, z},
                                                          {std::cos(ang), std::sin(ang), 0})
                                                 : rod_of(model_name, {across, along + jit, z},
                                                          {std::sin(ang), std::cos(ang), 0}));
            }
    }
    return bed;
}

// Every timed run starts from the state after the warm-up: the bed is still settling (its
// contacts grow), so runs over successive intervals would not do the same work, and the later
// thread counts would always get the heavier ones. 1 and 2 threads are bit-identical, so the
// final states must agree: a check that the same work was timed. Returns the wall seconds per
// thread count, one per repeat.
std::vector<std::vector<double>> time_blocks(Solver<3>& solver, long steps, int repeats, int max_threads) {
    const std::string start = solver.save_state();
    std::string end_state;
    std::vector<std::vector<double>> wall(max_threads + 1);
    for (int rep = 0; rep < repeats; ++rep)
        for (int th = 1; th <= max_threads; ++th) {
#ifdef _OPENMP
            omp_set_num_threads(th);
#endif
            solver.load_state(start);
            const double t0 = bench::now_s();
            for (long i = 0; i < steps; ++i) solver.step();
            wall[th].push_back(bench::now_s() - t0);
            std::string state = solver.save_state();
            if (end_state.empty()) end_state = std::move(state);
            else if (state != end_state)
                throw std::runtime_error(fmt::format("the run on {} thread(s) ended in another state", th));
        }
    return wall;
}

}  // namespace

int main(int argc, char** argv) try {
    const bench::Args args(argc, argv);
    const long target = args.integer("spheres", 10000);
    const long steps = args.integer("steps", 1000);
    const long warmup = args.integer("warmup", 400);
    const int repeats = static_cast<int>(args.integer("repeats", 3));
    const std::string model_name = args.str("model", "superposed");
    const int max_threads = static_cast<int>(args.integer("threads", 2));

    const Bed bed = make_bed(target, model_name);
    Solver<3> solver(bed.scene);
    solver.block_contacts = args.integer("block_contacts", solver.block_contacts);  // (contacts per force block)
    const long n_spheres = solver.bodies().n_spheres(), n_rods = bed.n_rods;
#ifdef _OPENMP
    omp_set_num_threads(max_threads);
#endif
    fmt::print("rodem rod bed ({}): {} rods, {} spheres, box {:.1f} mm, dt = {:g} s, warm-up {} steps\n", model_name,
               n_rods, n_spheres, bed.W * 1e3, solver.dt(), warmup);
    for (long i = 0; i < warmup; ++i) solver.step();
    const auto wall = time_blocks(solver, steps, repeats, max_threads);
    fmt::print("  after {} steps: {} listed pairs, {} active contacts, {} neighbour builds, KE {:.4g} J\n",
               solver.steps(), solver.neighbors().pairs.size(), solver.n_active_contacts(),
               solver.neighbors().n_builds, solver.kinetic_energy());
    fmt::print("  {:>7} {:>9} {:>16} {:>14} {:>16} {:>12}\n", "threads", "median_s", "sphere-steps/s", "rod-steps/s",
               "ns/sphere-step", "speedup");
    const double t1 = median(wall[1]);
    for (int th = 1; th <= max_threads; ++th) {
        const double t = median(wall[th]);
        const double ss = static_cast<double>(n_spheres) * steps / t, rs = static_cast<double>(n_rods) * steps / t;
        fmt::print("  {:>7} {:>9.4f} {:>16.4g} {:>14.4g} {:>16.2f} {:>12.3f}\n", th, t, ss, rs, 1e9 / ss, t1 / t);
        fmt::print("RESULT model={} spheres={} rods={} threads={} steps={} median_s={:.6f} sphere_steps_per_s={:.6g} "
                   "rod_steps_per_s={:.6g} ns_per_sphere_step={:.4f} speedup={:.4f}\n",
                   model_name, n_spheres, n_rods, th, steps, t, ss, rs, 1e9 / ss, t1 / t);
        bench::csv_append(args.str("csv", ""),
                          "model,spheres,rods,threads,steps,repeats,median_s,sphere_steps_per_s,rod_steps_per_s,"
                          "ns_per_sphere_step,ns_per_rod_step,speedup_vs_1",
                          fmt::format("{},{},{},{},{},{},{:.6f},{:.6g},{:.6g},{:.4f},{:.4f},{:.4f}", model_name,
                                      n_spheres, n_rods, th, steps, repeats, t, ss, rs, 1e9 / ss, 1e9 / rs, t1 / t));
    }
    return 0;
} catch (const std::exception& e) {
    std::cerr << "bench_scaling: " << e.what() << '\n';
    return 1;
}
