// SPDX-License-Identifier: MIT
// chute: the LAMMPS granular chute benchmark (bench/in.chute, data.chute) reproduced in rodem.
// Reads data.chute (32 000 spheres, type 2 = frozen base), sets up the same physics (see
// bench/README.md for the mapping) and reports sphere-steps/s over `steps` steps, plus the
// kinetic energy every 100 steps (translational and rotational, as LAMMPS's thermo `ke` and
// `c_1` with `norm no`) for the physics check against LAMMPS's log.
//
//   bench_chute [data=/path/data.chute] steps=1000 csv=results/bench/chute_rodem.csv [skin_growth=16] [block_contacts=4096] [dt=1e-4]
// Without data=, the data file is $RODEM_CHUTE_DIR/data.chute (bench/README.md).
#include <cmath>
#include <fstream>
#include <iostream>

#include <fmt/format.h>

#include "chute_common.hpp"
#include "rodem/solver.hpp"

using namespace rodem;

int main(int argc, char** argv) try {
    const bench::Args args(argc, argv);
    const std::string path = bench::chute_data_path(args);
    const long steps = args.integer("steps", 1000);
    const long ke_every = args.integer("ke_every", 100);
    const bench::Data data = bench::read_data(path);

    const bench::ChuteMaterials cm;  // (the mapping: bench/README.md)

    Scene scene;
    scene.path = path;
    scene.simulation.dimension = 3;
    scene.simulation.time_step = args.num("dt", 1e-4);  // (dt=: the error-cost sweep, bench/error_cost)
    scene.simulation.skin = 0.1;
    scene.simulation.skin_growth = args.num("skin_growth", scene.simulation.skin_growth);  // (1: LAMMPS's uniform skin)
    scene.simulation.gravity = bench::chute_gravity();
    for (int k = 0; k < 2; ++k) {
        MaterialSpec mat;
        mat.name = k == 0 ? "mobile" : "base";
        mat.density = 1.0;
        mat.contact = "linear";
        mat.stiffness = cm.k_n;
        mat.restitution = k == 0 ? cm.e_mobile : cm.e_base;
        mat.friction = cm.mu;
        mat.damping_mass = DampingMassKind::body;
        mat.tangential_stiffness_ratio = cm.kt_ratio;
        scene.materials.push_back(mat);
    }
    long n_base = 0;
    for (const auto& a : data.atoms) {
        RodSpec r;
        r.fixed = a.type == 2;
        r.material = r.fixed ? 1 : 0;
        n_base += r.fixed;
        r.model = RodModel::sphere;
        r.diameter = a.d;
        r.spheres = 1;
        r.spacing = a.d;
        r.position = a.x;
        r.axis = {0, 0, 1};
        r.velocity = r.fixed ? Vec3{} : a.v;
        r.angular_velocity = r.fixed ? Vec3{} : a.w;
        scene.rods.push_back(r);
    }
    const double t_setup = bench::now_s();
    Solver<3> solver(scene);
    // Contacts per force block (from the next neighbour build on; it changes the order of the sums).
    solver.block_contacts = args.integer("block_contacts", solver.block_contacts);
    using V = Solver<3>::Vec;
    solver.set_periodic({true, true, false}, V(data.lo[0], data.lo[1], data.lo[2]), V(data.hi[0], data.hi[1], data.hi[2]));
    const double setup_s = bench::now_s() - t_setup;
    const long n = static_cast<long>(data.atoms.size());

    auto energies = [&] {
        const auto& B = solver.bodies();
        double ke = 0.0, er = 0.0;
        for (int b : B.mobile) {
            ke += 0.5 * B.mass[b] * B.v[b].squaredNorm();
            er += 0.5 * B.w[b].dot(B.l[b]);
        }
        return std::pair{ke, er};
    };
    fmt::print("rodem chute: {} spheres ({} frozen), dt = {:g}, steps = {}, threads = {}\n", n, n_base, solver.dt(),
               steps, bench::threads());
    fmt::print("  restitution mobile-mobile {:.6f} (zeta {:.5f}), mobile-base {:.6f} (zeta {:.5f})\n", cm.e_mm,
               cm.zeta_mm, cm.e_mb, cm.zeta_mb);
    std::string ke_rows;
    const long builds0 = solver.neighbors().n_builds;
    const double loop_s = bench::timed_steps(steps, ke_every, [&] { solver.step(); }, energies, &ke_rows);
    const double rate = static_cast<double>(n) * static_cast<double>(steps) / loop_s;
    const long builds = solver.neighbors().n_builds - builds0;
    fmt::print("  setup {:.3f} s, loop {:.3f} s, {} neighbour builds, {} listed pairs, {} active contacts at the end\n",
               setup_s, loop_s, builds, solver.neighbors().pairs.size(), solver.n_active_contacts());
    fmt::print("RESULT code=rodem threads={} steps={} loop_s={:.6f} sphere_steps_per_s={:.6g}\n", bench::threads(),
               steps, loop_s, rate);
    bench::csv_append(args.str("csv", ""), "code,threads,spheres,steps,loop_s,sphere_steps_per_s,neighbor_builds",
                      fmt::format("rodem,{},{},{},{:.6f},{:.6g},{}", bench::threads(), n, steps, loop_s, rate, builds));
    const std::string ke_csv = args.str("ke_csv", "");
    if (!ke_csv.empty()) {
        std::ofstream out(ke_csv);
        out << "step,ke,erot\n" << ke_rows;
    }
    return 0;
} catch (const std::exception& e) {
    std::cerr << "bench_chute: " << e.what() << '\n';
    return 1;
}
