// SPDX-License-Identifier: MIT
#include "rodem/run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <numbers>

#include "rodem/insert.hpp"
#include "rodem/io/output.hpp"
#include "rodem/io/progress.hpp"
#include "rodem/io/checkpoint.hpp"
#include "rodem/io/out_dir.hpp"
#include "rodem/io/vtk.hpp"
#include "rodem/run_checks.hpp"
#include "rodem/run_state.hpp"
#include "rodem/solver.hpp"
#include "rodem/stress.hpp"

namespace rodem {
namespace {

template <int Dim>
std::string summary_json(const Solver<Dim>& solver, double wall_seconds, const std::string& extra) {
    const auto& b = solver.bodies();
    std::string s = fmt::format(
        "{{\n  \"dimension\": {},\n  \"steps\": {},\n  \"time\": {:.17g},\n  \"time_step\": {:.17g},\n"
        "  \"contact_time_min\": {:.17g},\n  \"stability_limit\": {:.17g},\n  \"wall_seconds\": {:.6f},\n"
        "  \"n_bodies\": {},\n  \"n_spheres\": {},\n  \"neighbor_builds\": {},\n{}  \"bodies\": [\n",
        Dim, solver.steps(), solver.time(), solver.dt(), solver.contact_time_min(), solver.stability_limit(),
        wall_seconds, b.n_bodies(), b.n_spheres(), solver.neighbors().n_builds, extra);
    const std::vector<int> order = b.by_id();
    for (std::size_t k = 0; k < order.size(); ++k) {
        const int i = order[k];
        double perp, axial;
        if constexpr (Dim == 3)
            perp = b.inertia[i][0], axial = b.inertia[i][2];
        else
            perp = b.inertia[i], axial = 0.0;
        s += fmt::format("    {{\"id\": {}, \"mass\": {:.17g}, \"inertia_perp\": {:.17g}, \"inertia_axial\": {:.17g}, "
                         "\"spheres\": {}, \"fixed\": {}}}{}\n",
                         b.id[i], b.mass[i], perp, axial, b.n_spheres_of(i), b.fixed[i] ? "true" : "false",
                         k + 1 < order.size() ? "," : "");
    }
    s += "  ]\n}\n";
    return s;
}

constexpr const char* discharge_header = "t,discharged_mass,discharged_count,in_hopper_count,flow_rate\n";
constexpr const char* orientation_header =
    "t,n_rods,order_parameter,director_x,director_y,director_z,mean_angle_to_vertical_deg\n";

template <int Dim>
std::string walls_csv(const Solver<Dim>& solver) {
    std::string o = "wall,type,vertex,x,y,z,remove_at\n";
    for (const auto& w : solver.walls()) {
        auto row = [&](const char* type, int k, const typename Space<Dim>::Vec& p) {
            o += fmt::format("{},{},{},{:.9g},{:.9g},{:.9g},{:.9g}\n", w.id, type, k, p[0], p[1], Dim == 3 ? p[Dim - 1] : 0.0,
                             w.remove_at);
        };
        if (w.kind == Wall<Dim>::plane) {
            row("plane_point", 0, w.point);
            row("plane_normal", 1, w.normal);
        } else {
            for (std::size_t k = 0; k < w.vertices.size(); ++k) row(Dim == 3 ? "polygon" : "segment", static_cast<int>(k), w.vertices[k]);
        }
    }
    return o;
}

/// Rods as segments between their end sphere centres, for the PNG snapshots.
template <int Dim>
std::string snapshot_csv(const Bodies<Dim>& b) {
    std::string o = "id,x0,y0,z0,x1,y1,z1,diameter\n";
    for (int i : b.by_id()) {
        const auto& p = b.sphere_x[b.first_sphere[i]];
        const auto& q = b.sphere_x[b.first_sphere[i + 1] - 1];
        const double pz = Dim == 3 ? p[Dim - 1] : 0.0, qz = Dim == 3 ? q[Dim - 1] : 0.0;
        o += fmt::format("{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", b.id[i], p[0], p[1], pz, q[0], q[1], qz,
                         b.shape[i].d);
    }
    return o;
}

/// Order of the rod axes in the hopper: largest eigenvalue of Q = <(Dim u u^T - I)/(Dim - 1)>
/// (1 aligned, 0 isotropic), its eigenvector, and the mean angle of the axis lines to the vertical.
template <int Dim>
std::string orientation_row(const Bodies<Dim>& b, double t, double above) {
    using Mat = Eigen::Matrix<double, Dim, Dim>;
    Mat q = Mat::Zero();
    double angle = 0.0;
    int n = 0;
    for (int i = 0; i < b.n_bodies(); ++i) {
        if (b.fixed[i] || b.shape[i].N < 2 || !(b.x[i][Dim - 1] > above)) continue;
        const auto u = b.axis(i);
        q += (Dim * u * u.transpose() - Mat::Identity()) / (Dim - 1.0);
        angle += std::acos(std::min(1.0, std::abs(u[Dim - 1]))) * 180.0 / std::numbers::pi;
        ++n;
    }
    if (n == 0) return fmt::format("{:.9g},0,0,0,0,0,0\n", t);
    q /= n;
    Eigen::SelfAdjointEigenSolver<Mat> es(q);
    const auto dir = es.eigenvectors().col(Dim - 1);
    return fmt::format("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", t, n, es.eigenvalues()[Dim - 1], std::abs(dir[0]),
                       Dim == 3 ? std::abs(dir[1]) : std::abs(dir[1]), Dim == 3 ? std::abs(dir[2]) : 0.0, angle / n);
}

/// The solver of a validated scene. Its optional speed bound stays off (a body that falls or is
/// thrown freely is no instability): the energy budget in the loop guards instead.
template <int Dim>
std::unique_ptr<Solver<Dim>> build_solver(const Scene& scene) {
    return std::make_unique<Solver<Dim>>(scene);
}

/// Where a restart finds the bodies.csv it continues: in the output directory, else in the
/// directory of the run that wrote the checkpoint (DIR/checkpoints/t_*.ckpt).
std::vector<std::filesystem::path> series_sources(const std::filesystem::path& dir, const std::string& restart) {
    const auto run_dir = std::filesystem::path(restart).parent_path().parent_path();
    std::vector<std::filesystem::path> v;
    for (const auto& d : {dir, run_dir}) v.push_back(d / "bodies.csv.partial"), v.push_back(d / "bodies.csv");
    return v;
}

template <int Dim>
RunReport run_dim(const Scene& scene, const RunOptions& opt) {
    // Everything that can refuse the run does so before anything is written.
    check_scene_size(scene, opt.force);
    const auto built = build_solver<Dim>(scene);
    Solver<Dim>& solver = *built;
    const RunPlan plan = plan_run(scene, solver, opt.force);
    const auto& out = scene.output;
    LoopState st;
    for (const auto& src : scene.sources) st.sources.push_back({Rng(src.seed), 0, 0, 0});
    const bool restarted = !opt.restart.empty();
    const long n_steps = plan.steps;
    if (restarted) restore_checkpoint(opt.restart, scene, n_steps, solver, st);
    RunReport rep;
    rep.out_dir = opt.out_dir.empty() ? out.directory : opt.out_dir;
    const std::filesystem::path dir(rep.out_dir);
    check_out_dir(dir, !restarted, opt.overwrite);
    const int every = out.every;
    make_out_dir(dir, !restarted);
    // A periodic box writes wrapped centres, and bodies.csv the unwrapped ones too.
    const bool periodic = solver.periodic().any;
    auto rows = [&](const std::string& prefix, bool unwrapped) {
        return periodic ? body_rows(solver.bodies(), prefix, solver.periodic(), solver.unwrap_shift(), unwrapped)
                        : body_rows(solver.bodies(), prefix);
    };
    std::unique_ptr<SeriesFile> series;
    if (every > 0) {
        series = std::make_unique<SeriesFile>(dir / "bodies.csv");
        if (restarted && st.series_every == every) {
            if (!series->resume(series_sources(dir, opt.restart), st.series_bytes, st.series_crc))
                throw SceneError(fmt::format("{}: does not hold the rows up to the checkpoint's time ({} bytes), nor "
                                             "does the checkpoint's run directory: cannot continue bodies.csv",
                                             (dir / "bodies.csv").string(), st.series_bytes));
        } else {  // a new series (also a restart that turns it on or changes its stride)
            series->create();
            series->write(std::string("t,") + body_columns + (periodic ? unwrapped_columns : "") + "\n");
            series->write(rows(fmt::format("{:.17g},", solver.time()), true));
        }
    }
    st.series_every = every;
    StressSeries stress(dir / "stress.csv", out.stress_every, restarted, solver.time());
    if (!opt.quiet)
        fmt::print("rodem: {}D, {} bodies ({} spheres), {} steps of dt = {:.4g} s to t = {:.6g} s{}; writing {}\n", Dim,
                   solver.bodies().n_bodies(), solver.bodies().n_spheres(), n_steps - solver.steps(), solver.dt(),
                   scene.simulation.duration, restarted ? fmt::format(" from t = {:.6g} s", solver.time()) : "",
                   rep.out_dir),
            std::fflush(stdout);
    const auto start = std::chrono::steady_clock::now();
    auto stride = [&](double every_s) { return every_s > 0.0 ? std::max(1L, std::lround(every_s / solver.dt())) : 0L; };
    const long vtk_stride = stride(out.vtk_every), ck_stride = stride(out.checkpoint_every),
               stats_stride = stride(out.stats_every);
    std::vector<long> snapshot_steps;
    for (double t : out.snapshots) snapshot_steps.push_back(std::lround(t / solver.dt()));
    const bool has_sink = std::isfinite(scene.simulation.sink);
    const int up = Dim - 1;
    if (vtk_stride > 0) std::filesystem::create_directories(dir / "vtk");
    if (ck_stride > 0) std::filesystem::create_directories(dir / "checkpoints");
    if (!snapshot_steps.empty()) std::filesystem::create_directories(dir / "snapshots");
    write_file_atomic(dir / "walls.csv", walls_csv(solver));

    auto write_series = [&] {
        if (stats_stride > 0) {
            write_file_atomic(dir / "discharge.csv", discharge_header + st.discharge_rows);
            write_file_atomic(dir / "orientation.csv", orientation_header + st.orientation_rows);
        }
        stress.write();
    };
    auto in_hopper = [&] {
        int n = 0;
        const auto& b = solver.bodies();
        for (int i : b.mobile) n += b.x[i][up] > out.outlet_height && b.id[i] != st.pending_id;
        return n;
    };
    auto save = [&](const std::filesystem::path& path) {
        if (series) series->sync(), st.series_bytes = series->bytes(), st.series_crc = series->crc();
        write_file_atomic(path, checkpoint_file(scene, solver, st));
    };
    // What happens at the end of every step (and at step 0 of a fresh run), in this order:
    // sink, sources, then the outputs of that time, then a checkpoint.
    auto after_step = [&](bool first) {
        if (has_sink && !first) {
            auto& b = solver.bodies();
            std::vector<int> gone;
            for (int i : b.mobile) {
                if (b.id[i] == st.pending_id) {
                    gone.push_back(i);  // counted when it crossed the sink
                } else if (b.x[i][up] < scene.simulation.sink) {
                    gone.push_back(i);
                    st.discharged_mass += b.mass[i];
                    ++st.discharged_count;
                }
            }
            st.pending_id = -1;
            solver.remove_bodies(gone);  // may empty the system: the solver handles zero bodies
        }
        for (std::size_t k = 0; k < scene.sources.size(); ++k) pour(solver, scene.sources[k], st.sources[k]);
        const long s = solver.steps();
        const double t = solver.time();
        if (stats_stride > 0 && s % stats_stride == 0) {
            const double rate = st.have_stats && t > st.last_stats_t
                                    ? (st.discharged_mass - st.last_stats_mass) / (t - st.last_stats_t)
                                    : 0.0;
            st.discharge_rows += fmt::format("{:.9g},{:.9g},{},{},{:.9g}\n", t, st.discharged_mass, st.discharged_count,
                                             in_hopper(), rate);
            st.orientation_rows += orientation_row(solver.bodies(), t, out.outlet_height);
            st.last_stats_t = t, st.last_stats_mass = st.discharged_mass, st.have_stats = true;
        }
        if (vtk_stride > 0 && s % vtk_stride == 0) {
            const std::string name = fmt::format("vtk/frame_{:06d}.vtp", st.frames.size());
            write_file_atomic(dir / name, vtp_text(solver.bodies()));
            st.frames.emplace_back(t, name);
            write_file_atomic(dir / "rods.pvd", pvd_text(st.frames));
        }
        for (std::size_t k = 0; k < snapshot_steps.size(); ++k)
            if (s == snapshot_steps[k])
                write_file_atomic(dir / fmt::format("snapshots/rods_t{:.3f}.csv", out.snapshots[k]),
                                  snapshot_csv(solver.bodies()));
        if (series && !first && s % every == 0)
            series->write(rows(fmt::format("{:.17g},", t), true));
        if (stress.due(s)) stress.sample(solver);
        if (ck_stride > 0 && s % ck_stride == 0 && !first) {
            save(dir / fmt::format("checkpoints/t_{:011.6f}.ckpt", t));
            write_series();
        }
    };
    if (!restarted) after_step(true);
    st.energy.overlap = plan.max_overlap;
    check_energy(solver, st.energy);  // (the references of the bodies present now)
    Progress progress(scene.simulation.duration, opt.quiet);
    progress.reset(solver.time(), solver.steps());
    constexpr long energy_every = 16;  // steps between energy checks: an instability grows for many more
    while (solver.steps() < n_steps) {
        try {
            solver.step();
            if (solver.steps() % energy_every == 0 || solver.steps() == n_steps) check_energy(solver, st.energy);
        } catch (const SimulationError& e) {
            // Keep the state that went wrong for inspection (restartable with --restart), then
            // report: body, time, step and cause are in the message.
            const auto path = dir / fmt::format("checkpoints/abort_t_{:011.6f}.ckpt", solver.time());
            std::filesystem::create_directories(path.parent_path());
            save(path);
            throw SimulationError(std::string(e.what()) + "; state written to " + path.string());
        }
        after_step(false);
        progress.update(solver.time(), solver.steps(), solver.bodies().n_bodies());
    }
    progress.done();
    rep.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rep.steps = solver.steps();
    rep.time_step = solver.dt();
    for (const auto& s : st.sources) rep.inserted += s.inserted, rep.dropped += s.dropped;
    rep.discharged_count = st.discharged_count;
    rep.discharged_mass = st.discharged_mass;
    rep.n_bodies = solver.bodies().n_bodies();
    const std::string extra = fmt::format(
        "  \"restarted_from\": \"{}\",\n  \"inserted\": {},\n  \"dropped\": {},\n  \"discharged_count\": {},\n"
        "  \"discharged_mass\": {:.17g},\n  \"in_hopper_count\": {},\n",
        opt.restart, rep.inserted, rep.dropped, rep.discharged_count, rep.discharged_mass, in_hopper());
    write_file_atomic(dir / "final_state.csv", std::string(body_columns) + "\n" + rows("", false));
    write_file_atomic(dir / "summary.json", summary_json(solver, rep.wall_seconds, extra));
    write_series();
    if (series) series->commit();
    if (!opt.quiet) {
        fmt::print("rodem: {}D, {} bodies ({} spheres), {} steps of dt = {:.4g} s (t_c,min = {:.4g} s) to t = {:.6g} s "
                   "in {:.3f} s wall; wrote {}/final_state.csv, summary.json{}\n",
                   Dim, solver.bodies().n_bodies(), solver.bodies().n_spheres(), rep.steps, rep.time_step,
                   solver.contact_time_min(), solver.time(), rep.wall_seconds, rep.out_dir,
                   every > 0 ? ", bodies.csv" : "");
        if (!scene.sources.empty() || has_sink)
            fmt::print("rodem: poured {} rods ({} dropped), discharged {} ({:.4g} kg), {} still in the hopper\n",
                       rep.inserted, rep.dropped, rep.discharged_count, rep.discharged_mass, in_hopper());
    }
    return rep;
}

}  // namespace

RunReport run(const Scene& scene, const RunOptions& options) {
    return scene.simulation.dimension == 2 ? run_dim<2>(scene, options) : run_dim<3>(scene, options);
}

std::string check(const Scene& scene, const RunOptions& options) {
    check_scene_size(scene, options.force);
    if (scene.simulation.dimension == 2) {
        const auto solver = build_solver<2>(scene);
        return describe(plan_run(scene, *solver, options.force));
    }
    const auto solver = build_solver<3>(scene);
    return describe(plan_run(scene, *solver, options.force));
}

}  // namespace rodem
