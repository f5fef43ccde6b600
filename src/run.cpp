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
#include "rodem/io/state_bytes.hpp"
#include "rodem/io/vtk.hpp"
#include "rodem/solver.hpp"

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

/// Everything the run loop adds to the solver's state; saved in checkpoints with it.
struct LoopState {
    std::vector<SourceState> sources;
    double discharged_mass = 0.0;
    long discharged_count = 0;
    double last_stats_t = 0.0, last_stats_mass = 0.0;
    bool have_stats = false;
    /// Id of a discharged rod kept (at rest, below the sink) because removing it would have emptied
    /// the system, which the neighbour list does not survive (verification/hopper/SOLVER_REQUESTS.md);
    /// it is counted already and removed as soon as another body exists. -1: none.
    int pending_id = -1;
    std::vector<std::pair<double, std::string>> frames;  ///< ParaView frames so far
    std::string discharge_rows, orientation_rows;        ///< time-series rows so far
};

constexpr const char* discharge_header = "t,discharged_mass,discharged_count,in_hopper_count,flow_rate\n";
constexpr const char* orientation_header =
    "t,n_rods,order_parameter,director_x,director_y,director_z,mean_angle_to_vertical_deg\n";

void put_string(ByteWriter& w, const std::string& s) {
    w.put(static_cast<std::uint64_t>(s.size()));
    w.bytes += s;
}
std::string get_string(ByteReader& r) {
    std::uint64_t n = 0;
    r.get(n);
    r.need(n);
    std::string s(r.bytes.substr(r.pos, n));
    r.pos += n;
    return s;
}

template <int Dim>
std::string checkpoint_bytes(const Solver<Dim>& solver, const LoopState& st) {
    ByteWriter w;
    w.bytes = "RODEMCK1";
    w.put(Dim);
    w.put(static_cast<std::uint64_t>(st.sources.size()));
    for (const auto& s : st.sources) w.put(s.rng.s), w.put(s.inserted), w.put(s.dropped), w.put(s.retry_step);
    w.put(st.discharged_mass), w.put(st.discharged_count), w.put(st.last_stats_t), w.put(st.last_stats_mass);
    w.put(st.have_stats);
    w.put(st.pending_id);
    w.put(static_cast<std::uint64_t>(st.frames.size()));
    for (const auto& [t, f] : st.frames) w.put(t), put_string(w, f);
    put_string(w, st.discharge_rows);
    put_string(w, st.orientation_rows);
    put_string(w, solver.save_state());
    return w.bytes;
}

/// Restores a checkpoint; a file that does not fit the scene is bad input (SceneError).
template <int Dim>
void load_checkpoint(const std::string& path, Solver<Dim>& solver, LoopState& st) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError(path + ":0: restart: cannot open the checkpoint file");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto bad = [&](const std::string& why) { throw SceneError(path + ":0: restart: " + why); };
    if (bytes.substr(0, 8) != "RODEMCK1") bad("not a rodem checkpoint (bad magic)");
    try {
        ByteReader r{bytes, 8};
        int dim = 0;
        r.get(dim);
        if (dim != Dim) bad(fmt::format("checkpoint is {}D, the scene is {}D", dim, Dim));
        std::uint64_t n = 0;
        r.get(n);
        if (n != st.sources.size()) bad(fmt::format("checkpoint has {} sources, the scene {}", n, st.sources.size()));
        for (auto& s : st.sources) r.get(s.rng.s), r.get(s.inserted), r.get(s.dropped), r.get(s.retry_step);
        r.get(st.discharged_mass), r.get(st.discharged_count), r.get(st.last_stats_t), r.get(st.last_stats_mass);
        r.get(st.have_stats);
        r.get(st.pending_id);
        r.get(n);
        if (n > bytes.size()) bad("checkpoint is truncated or corrupt");
        st.frames.resize(n);
        for (auto& [t, f] : st.frames) r.get(t), f = get_string(r);
        st.discharge_rows = get_string(r);
        st.orientation_rows = get_string(r);
        const std::string state = get_string(r);
        if (r.pos != bytes.size()) bad("checkpoint has trailing bytes");
        solver.load_state(state);
    } catch (const SceneError&) {
        throw;
    } catch (const std::exception& e) {
        bad(e.what());
    }
}

/// A speed no rod reaches without a fault: three times the free-fall speed across the scene plus
/// the fastest initial surface speed, plus 1 m/s.
template <int Dim>
double speed_bound(const Scene& scene) {
    double lo = 1e300, hi = -1e300, v0 = 0.0;
    const int up = Dim - 1;
    auto see = [&](const Vec3& p) { lo = std::min(lo, p[up]), hi = std::max(hi, p[up]); };
    auto speed = [&](const RodSpec& r) {
        const double w = std::sqrt(r.angular_velocity[0] * r.angular_velocity[0] + r.angular_velocity[1] * r.angular_velocity[1] +
                                   r.angular_velocity[2] * r.angular_velocity[2]);
        const double v = std::sqrt(r.velocity[0] * r.velocity[0] + r.velocity[1] * r.velocity[1] + r.velocity[2] * r.velocity[2]);
        v0 = std::max(v0, v + w * (0.5 * (r.spheres - 1) * r.spacing + 0.5 * r.length + r.diameter));
    };
    for (const auto& r : scene.rods) see(r.position), speed(r);
    for (const auto& src : scene.sources) see(src.region_min), see(src.region_max), speed(src.rod);
    for (const auto& w : scene.walls) {
        see(w.point);
        for (const auto& v : w.vertices) see(v);
    }
    if (std::isfinite(scene.simulation.sink)) see(Vec3{scene.simulation.sink, scene.simulation.sink, scene.simulation.sink});
    const auto& g = scene.simulation.gravity;
    const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const double h = hi > lo ? hi - lo : 0.0;
    return 3.0 * (std::sqrt(2.0 * gn * h) + v0) + 1.0;
}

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

template <int Dim>
RunReport run_dim(const Scene& scene, const RunOptions& opt) {
    Solver<Dim> solver(scene);  // throws SceneError before anything is written
    solver.speed_limit = speed_bound<Dim>(scene);
    const auto& out = scene.output;
    LoopState st;
    for (const auto& src : scene.sources) st.sources.push_back({Rng(src.seed), 0, 0, 0});
    const bool restarted = !opt.restart.empty();
    if (restarted) load_checkpoint(opt.restart, solver, st);
    RunReport rep;
    rep.out_dir = opt.out_dir.empty() ? out.directory : opt.out_dir;
    const std::filesystem::path dir(rep.out_dir);
    std::filesystem::create_directories(dir);
    const auto start = std::chrono::steady_clock::now();
    const long n_steps = static_cast<long>(std::ceil(scene.simulation.duration / solver.dt() - 1e-9));
    auto stride = [&](double every) { return every > 0.0 ? std::max(1L, std::lround(every / solver.dt())) : 0L; };
    const long vtk_stride = stride(out.vtk_every), ck_stride = stride(out.checkpoint_every),
               stats_stride = stride(out.stats_every);
    std::vector<long> snapshot_steps;
    for (double t : out.snapshots) snapshot_steps.push_back(std::lround(t / solver.dt()));
    const bool has_sink = std::isfinite(scene.simulation.sink);
    const int up = Dim - 1;

    const int every = scene.output.every;
    std::unique_ptr<AtomicFile> series;
    if (every > 0) {
        series = std::make_unique<AtomicFile>(dir / "bodies.csv");
        series->write(std::string("t,") + body_columns + "\n");
        if (restarted) {  // keep the rows up to the checkpoint's time, drop the rest
            std::ifstream old(dir / "bodies.csv");
            std::string line;
            std::getline(old, line);
            while (std::getline(old, line))
                if (std::strtod(line.c_str(), nullptr) <= solver.time()) series->write(line + "\n");
        } else {
            series->write(body_rows(solver.bodies(), fmt::format("{:.17g},", solver.time())));
        }
    }
    if (vtk_stride > 0) std::filesystem::create_directories(dir / "vtk");
    if (ck_stride > 0) std::filesystem::create_directories(dir / "checkpoints");
    if (!snapshot_steps.empty()) std::filesystem::create_directories(dir / "snapshots");
    write_file_atomic(dir / "walls.csv", walls_csv(solver));

    auto write_series = [&] {
        if (stats_stride > 0) {
            write_file_atomic(dir / "discharge.csv", discharge_header + st.discharge_rows);
            write_file_atomic(dir / "orientation.csv", orientation_header + st.orientation_rows);
        }
    };
    auto in_hopper = [&] {
        int n = 0;
        const auto& b = solver.bodies();
        for (int i : b.mobile) n += b.x[i][up] > out.outlet_height && b.id[i] != st.pending_id;
        return n;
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
            st.pending_id = -1;  // kept in checkpoints for compatibility; no body is parked any more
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
        if (ck_stride > 0 && s % ck_stride == 0 && !first) {
            write_file_atomic(dir / fmt::format("checkpoints/t_{:011.6f}.ckpt", t), checkpoint_bytes(solver, st));
            write_series();
        }
    };
    if (!restarted) after_step(true);
    Progress progress(scene.simulation.duration, opt.quiet);
    progress.reset(solver.time(), solver.steps());
    while (solver.steps() < n_steps) {
        try {
            solver.step();
        } catch (const SimulationError& e) {
            // Keep the state that went wrong for inspection (restartable with --restart), then
            // report: body, time, step and cause are in the message.
            const auto path = dir / fmt::format("checkpoints/abort_t_{:011.6f}.ckpt", solver.time());
            std::filesystem::create_directories(path.parent_path());
            write_file_atomic(path, checkpoint_bytes(solver, st));
            throw SimulationError(std::string(e.what()) + "; state written to " + path.string());
        }
        after_step(false);
        if (series && solver.steps() % every == 0)
            series->write(body_rows(solver.bodies(), fmt::format("{:.17g},", solver.time())));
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
    write_file_atomic(dir / "final_state.csv", std::string(body_columns) + "\n" + body_rows(solver.bodies(), ""));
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

}  // namespace rodem
