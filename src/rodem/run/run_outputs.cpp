// SPDX-License-Identifier: MIT
#include "rodem/run/run_outputs.hpp"

#include <sys/resource.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "rodem/io/out_dir.hpp"
#include "rodem/io/run_files.hpp"
#include "rodem/io/vtk.hpp"

namespace rodem {
namespace {

constexpr const char* discharge_header = "t,discharged_mass,discharged_count,in_hopper_count,flow_rate\n";
constexpr const char* orientation_header =
    "t,n_rods,order_parameter,director_x,director_y,director_z,mean_angle_to_vertical_deg\n";

/// Where a restart finds the earlier part of a time series it continues, first found first:
/// `names` in the output directory, then in the directory of the run that wrote the checkpoint
/// (DIR/checkpoints/t_*.ckpt). None for a fresh run.
std::vector<std::filesystem::path> restart_sources(const std::filesystem::path& dir, const std::string& restart,
                                                   std::initializer_list<const char*> names) {
    if (restart.empty()) return {};
    const auto run_dir = std::filesystem::path(restart).parent_path().parent_path();
    std::vector<std::filesystem::path> v;
    for (const auto& d : {dir, run_dir})
        for (const char* n : names) v.push_back(d / n);
    return v;
}

/// The side of the square a plane wall is drawn as: the largest extent of the finite walls,
/// the rods and the source regions (0.1 m when there are none).
double drawing_size(const Scene& scene) {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    auto add = [&](const Vec3& p) {
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    };
    for (const auto& w : scene.walls)
        for (const auto& v : w.vertices) add(v);
    for (const auto& r : scene.rods) add(r.position);
    for (const auto& src : scene.sources) add(src.region_min), add(src.region_max);
    double size = 0.0;
    for (int a = 0; a < 3; ++a) size = std::max(size, hi[a] - lo[a]);
    return size > 0.0 ? 1.2 * size : 0.1;
}

/// checkpoints/t_TIME.ckpt at the time asked for (k checkpoint_every, not the step's k stride dt,
/// which rounding moves off it): 6 decimals, more for a finer period.
std::string checkpoint_name(double t_requested, double every) {
    const int decimals = every >= 1e-6 ? 6 : std::min(17, static_cast<int>(std::ceil(-std::log10(every))) + 1);
    return fmt::format("checkpoints/t_{:0{}.{}f}.ckpt", t_requested, decimals + 5, decimals);
}

}  // namespace

template <int Dim>
RunOutputs<Dim>::RunOutputs(Simulation<Dim>& sim, const std::filesystem::path& dir, const std::string& restart,
                            bool overwrite)
    : dir_(dir), restart_(restart), st_(&sim.state()),
      stress_(dir / "stress.csv", stress_header, sim.scene().output.stress_every, restart_sources(dir, restart, {"stress.csv"}),
              sim.solver().time()),
      wall_forces_(dir / "wall_forces.csv", wall_forces_header, sim.scene().output.wall_forces_every,
                   restart_sources(dir, restart, {"wall_forces.csv"}), sim.solver().time()),
      contacts_(sim.scene().output.contact_forces) {
    const bool restarted = sim.restarted();
    const auto& out = sim.scene().output;
    LoopState& st = sim.state();
    const auto* domain = sim.solver().domain();
    writes_ = !domain || domain->comm().root();
    // Process 0 of a distributed run prepares the directory; a refusal ends every process alike.
    std::string refused;
    try {
        if (writes_) check_out_dir(dir_, !restarted, overwrite), make_out_dir(dir_, !restarted);
    } catch (const SceneError& e) {
        refused = e.what();
    }
    if (domain) domain->comm().broadcast(refused);
    if (!refused.empty()) throw SceneError(refused);
    every_ = out.every;
    const Solver<Dim>& whole = view(sim);
    if (every_ > 0 && writes_) {
        series_ = std::make_unique<SeriesFile>(dir_ / "bodies.csv");
        if (restarted && st.series_every == every_) {
            const auto earlier = restart_sources(dir_, restart, {"bodies.csv.partial", "bodies.csv"});
            if (!series_->resume(earlier, st.series_bytes, st.series_crc))
                throw SceneError(fmt::format("{}: does not hold the rows up to the checkpoint's time ({} bytes), nor "
                                             "does the checkpoint's run directory: cannot continue bodies.csv",
                                             (dir_ / "bodies.csv").string(), st.series_bytes));
        } else {  // a new series (also a restart that turns it on or changes its stride)
            series_->create();
            const bool periodic = whole.periodic().any;
            series_->write(std::string("t,") + body_columns + (periodic ? unwrapped_columns : "") + "\n");
            series_->write(rows(whole, fmt::format("{:.17g},", whole.time()), true));
        }
    }
    st.series_every = static_cast<int>(every_);
    vtk_stride_ = sim.stride(out.vtk_every), ck_stride_ = sim.stride(out.checkpoint_every);
    stats_stride_ = sim.stride(out.stats_every);
    for (double t : out.snapshots) snapshot_steps_.push_back(std::lround(t / sim.solver().dt()));
    if (vtk_stride_ > 0) plane_size_ = drawing_size(sim.scene());
    if (writes_) {
        if (vtk_stride_ > 0) std::filesystem::create_directories(dir_ / "vtk");
        if (ck_stride_ > 0) std::filesystem::create_directories(dir_ / "checkpoints");
        if (!snapshot_steps_.empty()) std::filesystem::create_directories(dir_ / "snapshots");
        write_file_atomic(dir_ / "walls.csv", walls_csv(sim.solver()));
    }
    sim.solver().record_contacts = records_at(sim, sim.solver().steps() + 1);
}

template <int Dim>
bool RunOutputs<Dim>::records_at(const Simulation<Dim>& sim, long s) const {
    if (wall_forces_.due(s)) return true;
    if (!contacts_) return false;
    const auto& st = sim.state();
    const double dt = sim.solver().dt();
    return s >= sim.plan().steps ||
           (vtk_stride_ > 0 && s >= std::lround(static_cast<double>(st.frames.size()) * sim.scene().output.vtk_every / dt));
}

template <int Dim>
void RunOutputs<Dim>::write_series() const {
    if (!writes_) return;
    if (stats_stride_ > 0) {
        write_file_atomic(dir_ / "discharge.csv", discharge_header + st_->discharge_rows);
        write_file_atomic(dir_ / "orientation.csv", orientation_header + st_->orientation_rows);
    }
    stress_.write();
    wall_forces_.write();
}

template <int Dim>
std::string RunOutputs<Dim>::rows(const Solver<Dim>& solver, const std::string& prefix, bool unwrapped) const {
    // A periodic box writes wrapped centres, and bodies.csv the unwrapped ones too.
    if (!solver.periodic().any) return body_rows(solver.bodies(), prefix);
    return body_rows(solver.bodies(), prefix, solver.periodic(), solver.unwrap_shift(), unwrapped);
}

template <int Dim>
void RunOutputs<Dim>::save(Simulation<Dim>& sim, const std::filesystem::path& path) {
    LoopState& st = sim.state();
    if (series_) series_->sync(), st.series_bytes = series_->bytes(), st.series_crc = series_->crc();
    // A distributed run's: every body gathered, one file, read back by any number of processes.
    // One process writes the same form (Domain::gather_alone), so the bytes are the same.
    const Solver<Dim>* whole = &view(sim);
    if (!sim.solver().domain()) {
        if (!whole_) whole_ = sim.bodiless_solver();
        Domain<Dim>::gather_alone(sim.solver(), *whole_);
        whole = whole_.get();
    }
    if (writes_) write_file_atomic(path, checkpoint_file(sim.scene(), *whole, st));
}

template <int Dim>
void RunOutputs<Dim>::write_frame(Simulation<Dim>& sim, const Solver<Dim>& solver) {
    LoopState& st = sim.state();
    if (!writes_) {  // (the frames' list is process 0's; the others count the frame)
        st.frames.emplace_back(solver.time(), "");
        return;
    }
    const std::string name = fmt::format("vtk/frame_{:06d}.vtp", st.frames.size());
    write_file_atomic(dir_ / name, vtp_text(solver.bodies()));
    write_file_atomic(dir_ / walls_frame_name(name), walls_vtp_text(solver.walls(), solver.time(), plane_size_));
    if (contacts_)
        write_file_atomic(dir_ / contacts_frame_name(name), contacts_vtp_text(solver.bodies(), last_contacts_));
    st.frames.emplace_back(solver.time(), name);
    write_file_atomic(dir_ / "rods.pvd", pvd_text(st.frames, true, contacts_));
}

template <int Dim>
void RunOutputs<Dim>::after_step(Simulation<Dim>& sim, bool first) {
    const auto& solver = sim.solver();
    const auto& out = sim.scene().output;
    LoopState& st = sim.state();
    const long s = solver.steps();
    const double t = solver.time();
    if (solver.record_contacts) last_contacts_ = contacts_by_id(solver);  // (collective)
    // Frame k at the step nearest k vtk_every (no drift from a rounded stride).
    const bool frame = vtk_stride_ > 0 && s >= std::lround(static_cast<double>(st.frames.size()) * out.vtk_every / solver.dt());
    const bool snapshot = std::find(snapshot_steps_.begin(), snapshot_steps_.end(), s) != snapshot_steps_.end();
    const bool row = series_due(first, s);
    if (frame || snapshot || row) {
        const Solver<Dim>& whole = view(sim);
        if (frame) write_frame(sim, whole);
        for (std::size_t k = 0; k < snapshot_steps_.size() && writes_; ++k)
            if (s == snapshot_steps_[k])
                write_file_atomic(dir_ / fmt::format("snapshots/rods_t{:.3f}.csv", out.snapshots[k]),
                                  snapshot_csv(whole.bodies()));
        if (row && writes_) series_->write(rows(whole, fmt::format("{:.17g},", t), true));
    }
    if (stress_.due(s)) stress_.add(stress_row(solver));  // (every process: the stress is summed over them all)
    if (wall_forces_.due(s) && !first) wall_forces_.add(wall_force_rows(last_contacts_, solver.walls(), t, static_cast<int>(sim.scene().walls.size())));
    sim.solver().record_contacts = records_at(sim, s + 1);
    if (ck_stride_ > 0 && s % ck_stride_ == 0 && !first) {
        const double asked = static_cast<double>(s / ck_stride_) * out.checkpoint_every;
        save(sim, dir_ / checkpoint_name(asked, out.checkpoint_every));
        write_series();
    }
}

template <int Dim>
const Solver<Dim>& RunOutputs<Dim>::view(Simulation<Dim>& sim) {
    auto* domain = sim.solver().domain();
    if (!domain) return sim.solver();
    if (!whole_) whole_ = sim.bodiless_solver();
    domain->gather(sim.solver(), *whole_);
    return writes_ ? *whole_ : sim.solver();
}

template <int Dim>
void RunOutputs<Dim>::finish(Simulation<Dim>& sim, double wall_seconds) {
    const auto& solver = sim.solver();
    const LoopState& st = sim.state();
    long inserted = 0, dropped = 0;
    for (const auto& s : st.sources) inserted += s.inserted, dropped += s.dropped;
    const std::string extra = fmt::format(
        "  \"restarted_from\": \"{}\",\n  \"inserted\": {},\n  \"dropped\": {},\n  \"discharged_count\": {},\n"
        "  \"discharged_mass\": {:.17g},\n  \"in_hopper_count\": {},\n  \"peak_memory_bytes\": {},\n",
        restart_, inserted, dropped, st.discharged_count, st.discharged_mass, sim.in_hopper(), peak_memory_bytes()) +
        summary_extra_;
    // A frame at the end too (unless the last one is of this time).
    if (vtk_stride_ > 0 && (st.frames.empty() || st.frames.back().first != solver.time())) write_frame(sim, solver);
    write_series();
    if (!writes_) return;
    write_file_atomic(dir_ / "final_state.csv", std::string(body_columns) + "\n" + rows(solver, "", false));
    write_file_atomic(dir_ / "summary.json", summary_json(solver, wall_seconds, extra));
    if (contacts_) write_file_atomic(dir_ / "contacts.csv", contacts_header + contact_rows(last_contacts_, solver.walls()));
    if (series_) series_->commit();
}

long peak_memory_bytes() {
    rusage use{};
    if (getrusage(RUSAGE_SELF, &use) != 0) return 0;
    return static_cast<long>(use.ru_maxrss) * 1024;  // (Linux gives kB)
}

template class RunOutputs<2>;
template class RunOutputs<3>;

}  // namespace rodem
