// SPDX-License-Identifier: MIT
#include "rodem/run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>

#include "rodem/io/output.hpp"
#include "rodem/solver.hpp"

namespace rodem {
namespace {

template <int Dim>
std::string summary_json(const Solver<Dim>& solver, double wall_seconds) {
    const auto& b = solver.bodies();
    std::string s = fmt::format(
        "{{\n  \"dimension\": {},\n  \"steps\": {},\n  \"time\": {:.17g},\n  \"time_step\": {:.17g},\n"
        "  \"contact_time_min\": {:.17g},\n  \"stability_limit\": {:.17g},\n  \"wall_seconds\": {:.6f},\n"
        "  \"n_bodies\": {},\n  \"n_spheres\": {},\n  \"neighbor_builds\": {},\n  \"bodies\": [\n",
        Dim, solver.steps(), solver.time(), solver.dt(), solver.contact_time_min(), solver.stability_limit(),
        wall_seconds, b.n_bodies(), b.n_spheres(), solver.neighbors().n_builds);
    for (int i = 0; i < b.n_bodies(); ++i) {
        double perp, axial;
        if constexpr (Dim == 3)
            perp = b.inertia[i][0], axial = b.inertia[i][2];
        else
            perp = b.inertia[i], axial = 0.0;
        s += fmt::format("    {{\"id\": {}, \"mass\": {:.17g}, \"inertia_perp\": {:.17g}, \"inertia_axial\": {:.17g}, "
                         "\"spheres\": {}, \"fixed\": {}}}{}\n",
                         b.id[i], b.mass[i], perp, axial, b.n_spheres_of(i), b.fixed[i] ? "true" : "false",
                         i + 1 < b.n_bodies() ? "," : "");
    }
    s += "  ]\n}\n";
    return s;
}

template <int Dim>
RunReport run_dim(const Scene& scene, const RunOptions& opt) {
    Solver<Dim> solver(scene);  // throws SceneError before anything is written
    RunReport rep;
    rep.out_dir = opt.out_dir.empty() ? scene.output.directory : opt.out_dir;
    const std::filesystem::path dir(rep.out_dir);
    std::filesystem::create_directories(dir);
    const auto start = std::chrono::steady_clock::now();
    const long n_steps = static_cast<long>(std::ceil(scene.simulation.duration / solver.dt() - 1e-9));
    const int every = scene.output.every;
    std::unique_ptr<AtomicFile> series;
    if (every > 0) {
        series = std::make_unique<AtomicFile>(dir / "bodies.csv");
        series->write(std::string("t,") + body_columns + "\n");
        series->write(body_rows(solver.bodies(), fmt::format("{:.17g},", solver.time())));
    }
    for (long k = 0; k < n_steps; ++k) {
        solver.step();
        if (series && solver.steps() % every == 0)
            series->write(body_rows(solver.bodies(), fmt::format("{:.17g},", solver.time())));
    }
    rep.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rep.steps = solver.steps();
    rep.time_step = solver.dt();
    write_file_atomic(dir / "final_state.csv", std::string(body_columns) + "\n" + body_rows(solver.bodies(), ""));
    write_file_atomic(dir / "summary.json", summary_json(solver, rep.wall_seconds));
    if (series) series->commit();
    if (!opt.quiet)
        fmt::print("rodem: {}D, {} bodies ({} spheres), {} steps of dt = {:.4g} s (t_c,min = {:.4g} s) to t = {:.6g} s "
                   "in {:.3f} s wall; wrote {}/final_state.csv, summary.json{}\n",
                   Dim, solver.bodies().n_bodies(), solver.bodies().n_spheres(), rep.steps, rep.time_step,
                   solver.contact_time_min(), solver.time(), rep.wall_seconds, rep.out_dir,
                   every > 0 ? ", bodies.csv" : "");
    return rep;
}

}  // namespace

RunReport run(const Scene& scene, const RunOptions& options) {
    return scene.simulation.dimension == 2 ? run_dim<2>(scene, options) : run_dim<3>(scene, options);
}

}  // namespace rodem
