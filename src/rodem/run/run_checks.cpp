// SPDX-License-Identifier: MIT
#include "rodem/run/run_checks.hpp"

#include <fmt/format.h>

#include <cstring>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "rodem/geometry/segment.hpp"
#include "rodem/parallel/domain.hpp"

namespace rodem {
namespace {

const char* force_hint = "use --force to run anyway";

double rod_reach(const RodSpec& r) { return 0.5 * ((r.spheres - 1) * r.spacing + r.length) + 0.5 * r.diameter; }

/// Where a body of the scene comes from, for messages: rod[i] or the source that poured it.
struct Origin {
    std::string key;
    int line = 0;
};

template <int Dim>
Origin origin_of(const Scene& scene, int body_id) {
    if (body_id >= 0 && body_id < static_cast<int>(scene.rods.size()))
        return {fmt::format("rod[{}]", body_id), scene.rods[body_id].line};
    return {fmt::format("body {}", body_id), scene.simulation.line};
}

/// Overlap [m] of listed pair p (capsules: of their core segments).
template <int Dim>
double pair_overlap(const Solver<Dim>& s, const PairContact<Dim>& p) {
    using Vec = typename Space<Dim>::Vec;
    const auto& B = s.bodies();
    const Vec xi = B.sphere_x[p.i], xj = B.sphere_x[p.j] + s.neighbors().shift[p.image];
    const double hi = B.sphere_half_length[p.i], hj = B.sphere_half_length[p.j];
    const double rs = B.sphere_r[p.i] + B.sphere_r[p.j];
    if (hi == 0.0 && hj == 0.0) return rs - (xj - xi).norm();
    const Vec ai = B.a[B.sphere_body[p.i]], aj = B.a[B.sphere_body[p.j]];
    const Vec p0 = xi - hi * ai, u = 2.0 * hi * ai, q0 = xj - hj * aj, v = 2.0 * hj * aj;
    return rs - std::sqrt(geometry::segment_distance2(p0, u, q0, v));
}

template <int Dim>
double wall_overlap(const Solver<Dim>& s, const WallContact<Dim>& c) {
    using Vec = typename Space<Dim>::Vec;
    const auto& B = s.bodies();
    const auto& w = s.walls()[c.wall];
    const double h = B.sphere_half_length[c.sphere], r = B.sphere_r[c.sphere];
    Vec n;
    if (h == 0.0) return w.overlap(B.sphere_x[c.sphere], r, n);
    const Vec a = B.a[B.sphere_body[c.sphere]];
    return w.core_overlap(Vec(B.sphere_x[c.sphere] - h * a), Vec(2.0 * h * a), r);
}

/// Returns the largest overlap [m].
template <int Dim>
double check_initial_overlaps(const Scene& scene, const Solver<Dim>& s) {
    const auto& B = s.bodies();
    const double tol = scene.simulation.start_overlap;
    double largest = 0.0;
    for (const auto& p : s.neighbors().pairs) {
        const double d = std::min(B.sphere_r[p.i], B.sphere_r[p.j]) * 2.0;
        const double o = pair_overlap(s, p);
        largest = std::max(largest, o);
        if (o > tol * d) {
            const Origin a = origin_of<Dim>(scene, B.id[p.bi]), b = origin_of<Dim>(scene, B.id[p.bj]);
            scene.fail(a.line, a.key + ".position",
                       fmt::format("overlaps {} by {:.3g} of the smaller diameter at the start (tolerance {})", b.key,
                                   o / d, tol));
        }
    }
    for (const auto& c : s.neighbors().wall_contacts) {
        const double d = 2.0 * B.sphere_r[c.sphere];
        const double o = wall_overlap(s, c);
        if (s.walls()[c.wall].active(s.time())) largest = std::max(largest, o);
        if (o > tol * d && s.walls()[c.wall].active(s.time())) {
            const Origin a = origin_of<Dim>(scene, B.id[B.sphere_body[c.sphere]]);
            scene.fail(a.line, a.key + ".position",
                       fmt::format("overlaps wall[{}] by {:.3g} of its diameter at the start (tolerance {})", c.wall,
                                   o / d, tol));
        }
    }
    return largest;
}

/// The finest length of a rod's geometry [m]: its sphere spacing, or its diameter.
double finest(const RodSpec& r) {
    return r.spheres > 1 && r.model != RodModel::spherocylinder ? std::min(r.diameter, r.spacing) : r.diameter;
}

/// Positions beyond 1e9 of the finest length: their rounding error reaches the geometry.
constexpr double precision_ratio = 1e9;

double magnitude(const Vec3& x, int dim) {
    double m = 0.0;
    for (int a = 0; a < dim; ++a) m = std::max(m, std::abs(x[a]));
    return m;
}

void check_precision(const Scene& scene, const Vec3& x, double fine, int line, const std::string& key) {
    const double m = magnitude(x, scene.simulation.dimension);
    if (m > precision_ratio * fine)
        scene.fail(line, key,
                   fmt::format("a coordinate of {:.4g} m is more than {:.0e} times the finest length of the rods "
                               "({:.4g} m, a sphere spacing or diameter): double precision loses the geometry "
                               "there; is a coordinate in the wrong unit?",
                               m, precision_ratio, fine));
}

/// Every coordinate of the scene within the precision of the rods' geometry.
void check_scales(const Scene& scene) {
    const auto& sim = scene.simulation;
    double fine = 1e300;
    for (std::size_t i = 0; i < scene.rods.size(); ++i) {
        const auto& r = scene.rods[i];
        fine = std::min(fine, finest(r));
        check_precision(scene, r.position, finest(r), r.line, fmt::format("rod[{}].position", i));
    }
    for (std::size_t i = 0; i < scene.sources.size(); ++i) {
        const auto& src = scene.sources[i];
        fine = std::min(fine, finest(src.rod));
        check_precision(scene, src.region_min, finest(src.rod), src.line, fmt::format("source[{}].region_min", i));
        check_precision(scene, src.region_max, finest(src.rod), src.line, fmt::format("source[{}].region_max", i));
    }
    for (std::size_t i = 0; i < scene.walls.size(); ++i) {
        const auto& w = scene.walls[i];
        check_precision(scene, w.point, fine, w.line, fmt::format("wall[{}].point", i));
        for (const auto& v : w.vertices) check_precision(scene, v, fine, w.line, fmt::format("wall[{}].vertices", i));
    }
    if (sim.any_periodic()) {
        check_precision(scene, sim.box_min, fine, sim.line_box_min, "simulation.box_min");
        check_precision(scene, sim.box_max, fine, sim.line_box_max, "simulation.box_max");
        check_precision(scene, Vec3{sim.shear_offset, 0.0, 0.0}, fine, sim.line_shear_rate, "simulation.shear_offset");
    }
}

/// A source that can place no rod at all: one starting at or after the end of the run, or whose
/// region of rod centres lies wholly where every rod overlaps a plane wall present while it
/// pours (behind it, or closer to it than a sphere's radius), or wholly outside the periodic box.
void check_sources_can_pour(const Scene& scene) {
    const auto& sim = scene.simulation;
    const int dim = sim.dimension;
    const char* names = "xyz";
    for (std::size_t k = 0; k < scene.sources.size(); ++k) {
        const auto& src = scene.sources[k];
        if (src.start >= sim.duration)
            scene.fail(src.line, fmt::format("source[{}].start", k),
                       fmt::format("{:.6g} s is not before simulation.duration = {:.6g} s: the source would pour "
                                   "no rod",
                                   src.start, sim.duration));
        for (std::size_t j = 0; j < scene.walls.size(); ++j) {
            const auto& w = scene.walls[j];
            if (w.type != WallKind::plane || w.remove_at < std::min(src.stop, sim.duration)) continue;
            double nn = 0.0, reach = -1e300;
            for (int a = 0; a < dim; ++a) nn += w.normal[a] * w.normal[a];
            for (int corner = 0; corner < (1 << dim); ++corner) {
                double d = 0.0;  // signed distance of the corner to the wall's plane, times |n|
                for (int a = 0; a < dim; ++a)
                    d += ((corner >> a & 1 ? src.region_max[a] : src.region_min[a]) - w.point[a]) * w.normal[a];
                reach = std::max(reach, d / std::sqrt(nn));
            }
            if (reach < 0.5 * src.rod.diameter)
                scene.fail(src.line, fmt::format("source[{}].region_min", k),
                           fmt::format("the region lies wholly behind wall[{}] (or within a sphere radius of it): "
                                       "every rod it pours would overlap the wall, so it would pour none",
                                       j));
        }
        for (int a = 0; a < dim; ++a)
            if (sim.periodic[a] && (src.region_max[a] < sim.box_min[a] || src.region_min[a] >= sim.box_max[a]))
                scene.fail(src.line, fmt::format("source[{}].region_min", k),
                           fmt::format("the region [{:.6g}, {:.6g}] along {} lies wholly outside the periodic box "
                                       "[{:.6g}, {:.6g})",
                                       src.region_min[a], src.region_max[a], names[a], sim.box_min[a], sim.box_max[a]));
    }
}

double physical_memory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && size > 0 ? static_cast<double>(pages) * static_cast<double>(size) : 1e300;
}

std::string gb(double bytes) { return fmt::format("{:.3g} GB", bytes * 1e-9); }

}  // namespace

void check_scene_size(const Scene& scene, bool force) {
    const int dim = scene.simulation.dimension;
    check_scales(scene);
    check_sources_can_pour(scene);
    double bodies = static_cast<double>(scene.rods.size());
    int largest = -1;
    double most = 0.0;
    for (std::size_t k = 0; k < scene.sources.size(); ++k) {
        const auto& src = scene.sources[k];
        const double n = (src.stop - src.start) * src.rate;
        bodies += n;
        if (n > most) most = n, largest = static_cast<int>(k);
    }
    if (bodies > RunLimits::max_bodies && !force) {
        const int line = largest >= 0 ? scene.sources[largest].line : scene.simulation.line;
        scene.fail(line, largest >= 0 ? fmt::format("source[{}].rate", largest) : std::string("rod"),
                   fmt::format("{:.4g} bodies in all (rods and what the sources pour{}), beyond the limit {:.0e}; {}",
                               bodies,
                               scene.simulation.scale != 1.0 ? fmt::format(", at --scale {:.4g}", scene.simulation.scale) : "",
                               RunLimits::max_bodies, force_hint));
    }
    // The neighbour grid spans the bodies in cells of at least the smallest diameter.
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, d_min = 1e300;
    std::string far_key;
    int far_line = 0;
    double far = 0.0;
    auto see = [&](const Vec3& x, double reach, const std::string& key, int line) {
        for (int a = 0; a < dim; ++a) {
            lo[a] = std::min(lo[a], x[a] - reach), hi[a] = std::max(hi[a], x[a] + reach);
            if (std::abs(x[a]) > far) far = std::abs(x[a]), far_key = key, far_line = line;
        }
    };
    for (std::size_t i = 0; i < scene.rods.size(); ++i) {
        const auto& r = scene.rods[i];
        d_min = std::min(d_min, r.diameter);
        see(r.position, rod_reach(r), fmt::format("rod[{}].position", i), r.line);
    }
    for (std::size_t i = 0; i < scene.sources.size(); ++i) {
        const auto& s = scene.sources[i];
        d_min = std::min(d_min, s.rod.diameter);
        see(s.region_min, rod_reach(s.rod), fmt::format("source[{}].region_min", i), s.line);
        see(s.region_max, rod_reach(s.rod), fmt::format("source[{}].region_max", i), s.line);
    }
    double cells = 1.0;
    for (int a = 0; a < dim; ++a) cells *= (hi[a] - lo[a]) / d_min + 1.0;
    if (!(cells <= RunLimits::max_grid_cells))
        scene.fail(far_line, far_key,
                   fmt::format("the bodies span {:.3g} m, {:.3g} times the smallest diameter {:.3g} m: beyond the "
                               "neighbour grid ({:.0e} cells); is a coordinate in the wrong unit?",
                               far, far / d_min, d_min, RunLimits::max_grid_cells));
}

template <int Dim>
RunPlan plan_run(const Scene& scene, const Solver<Dim>& solver, bool force) {
    const auto& sim = scene.simulation;
    const auto& out = scene.output;
    RunPlan p;
    p.dimension = Dim;
    p.dt = solver.dt(), p.stability_limit = solver.stability_limit(), p.contact_time_min = solver.contact_time_min();
    p.duration = sim.duration;
    const double steps = std::ceil(sim.duration / solver.dt() - 1e-9);
    if (!(sim.duration / solver.dt() >= 1.0 - 1e-9))
        scene.fail(sim.line_duration, "simulation.duration",
                   fmt::format("{:.4g} s is shorter than one time step ({:.4g} s): the run would take no step",
                               sim.duration, solver.dt()));
    if (steps > RunLimits::max_steps && !force)
        scene.fail(sim.line_duration, "simulation.duration",
                   fmt::format("{:.4g} s at dt = {:.4g} s is {:.4g} steps, beyond the limit {:.0e}; {}", sim.duration,
                               solver.dt(), steps, RunLimits::max_steps, force_hint));
    p.steps = steps < 9e18 ? static_cast<long>(steps) : std::numeric_limits<long>::max();
    const auto& B = solver.bodies();
    p.bodies = B.n_bodies(), p.spheres = B.n_spheres();
    double bodies = p.bodies, spheres = p.spheres;
    for (const auto& src : scene.sources) {
        const double n = static_cast<double>(src.total());
        bodies += n, spheres += n * src.rod.spheres;
    }
    p.bodies_max = static_cast<long>(std::min(bodies, 9e18)), p.spheres_max = static_cast<long>(std::min(spheres, 9e18));
    // Output: bytes per row of 17-digit numbers, per frame, per checkpoint (state and series).
    auto count = [&](double every_s) { return every_s > 0.0 ? std::floor(steps / std::max(1.0, std::round(every_s / p.dt))) + 1 : 0.0; };
    struct Part {
        const char* key;
        int line;
        double bytes;
    };
    const Part parts[] = {
        {"output.every", out.line_every, out.every > 0 ? (std::floor(steps / out.every) + 1) * bodies * 300.0 : 0.0},
        {"output.vtk_every", out.line_vtk_every, count(out.vtk_every) * (spheres * 140.0 + bodies * 60.0 + 600.0)},
        {"output.checkpoint_every", out.line_checkpoint_every,
         count(out.checkpoint_every) * (bodies * 700.0 + spheres * 600.0 + count(out.stats_every) * 150.0 + 4096.0)},
        {"output.stats_every", out.line_stats_every, count(out.stats_every) * 150.0},
        {"output.snapshots", out.line, static_cast<double>(out.snapshots.size()) * bodies * 120.0},
    };
    p.output_bytes = bodies * 300.0 + 4096.0;  // final_state.csv, summary.json, walls.csv
    const Part* big = &parts[0];
    for (const auto& part : parts) {
        p.output_bytes += part.bytes;
        if (part.bytes > big->bytes) big = &part;
    }
    if (p.output_bytes > RunLimits::max_output_bytes && !force)
        scene.fail(big->line, big->key,
                   fmt::format("the outputs would take about {} ({} of them from {}), beyond the limit {}; {}",
                               gb(p.output_bytes), gb(big->bytes), big->key, gb(RunLimits::max_output_bytes), force_hint));
    p.memory_bytes = bodies * 1500.0 + spheres * 1500.0;
    if (p.memory_bytes > physical_memory() && !force)
        scene.fail(sim.line, "simulation",
                   fmt::format("{:.4g} bodies of {:.4g} spheres need about {} of memory, more than this machine has ({}); {}",
                               bodies, spheres, gb(p.memory_bytes), gb(physical_memory()), force_hint));
    if (sim.shear) {
        // Images sliding a diameter or more per step: no contact across the sheared faces resolves.
        double d_min = 1e300;
        for (const auto& r : scene.rods) d_min = std::min(d_min, r.diameter);
        for (const auto& src : scene.sources) d_min = std::min(d_min, src.rod.diameter);
        const int z = Dim - 1;
        const double slide = std::abs(sim.shear_rate) * (sim.box_max[z] - sim.box_min[z]) * solver.dt();
        if (!(slide < 0.5 * d_min))
            scene.fail(sim.line_shear_rate, "simulation.shear_rate",
                       fmt::format("the sheared faces slide {:.4g} m per time step ({:.4g} s), more than half the "
                                   "smallest diameter {:.4g} m",
                                   slide, solver.dt(), d_min));
    }
    p.max_overlap = check_initial_overlaps(scene, solver);
    return p;
}

std::string describe(const RunPlan& p) {
    return fmt::format(
        "  time step {:.4g} s (stability limit {:.4g} s, shortest contact time {:.4g} s)\n"
        "  {} steps to t = {:.6g} s\n"
        "  {} bodies ({} spheres) at the start, {} ({} spheres) with what the sources pour\n"
        "  estimated output {:.4g} MB, memory {:.4g} MB\n",
        p.dt, p.stability_limit, p.contact_time_min, p.steps, p.duration, p.bodies, p.spheres, p.bodies_max,
        p.spheres_max, p.output_bytes * 1e-6, p.memory_bytes * 1e-6);
}

template <int Dim>
void check_energy(const Solver<Dim>& solver, EnergyBudget& e) {
    // A sheared box is heated by its boundaries, a pressure-controlled one worked on by them: no
    // budget to hold it to.
    if (solver.periodic().shear || solver.target_pressure() > 0.0) return;
    const auto& B = solver.bodies();
    const auto g = solver.gravity();
    const double gn = g.norm();
    // What an overlap delta at the start can release: about m (pi delta / t_c)^2 / 2; at least
    // that of a thousandth of the diameter (the floor for bodies at rest without gravity).
    const double w = std::numbers::pi / solver.contact_time_min();
    double energy = 0.0, budget = 0.0, worst = -1e300;
    int worst_id = -1;
    std::vector<double> fresh;  // (id, gx, ke) of the references taken here now
    for (int b : B.mobile) {
        const auto id = static_cast<std::size_t>(B.id[b]);
        if (2 * id + 1 >= e.ref.size()) e.ref.resize(2 * id + 2, std::numeric_limits<double>::quiet_NaN());
        const double ke = 0.5 * B.mass[b] * B.v[b].squaredNorm() + 0.5 * Space<Dim>::dot(B.w[b], B.l[b]);
        const double gx = g.dot(B.x[b]);
        if (std::isnan(e.ref[2 * id])) e.ref[2 * id] = gx, e.ref[2 * id + 1] = ke, fresh.insert(fresh.end(), {double(id), gx, ke});
        const double mine = ke - B.mass[b] * (gx - e.ref[2 * id]);
        const double d = B.shape[b].d;
        const double v = w * std::max(e.overlap, 1e-3 * d);
        const double allowed = e.ref[2 * id + 1] + B.mass[b] * (0.5 * v * v + gn * d);
        energy += mine, budget += allowed;
        // (a body gone non-finite is the one to name: inf - inf compares false)
        const double excess = std::isfinite(mine) && std::isfinite(allowed) ? mine - allowed : 1e308;
        if (excess > worst || worst_id < 0) worst = excess, worst_id = B.id[b];
    }
    if (const auto* domain = solver.domain()) {
        // Distributed: the totals of every process, summed in process order on each, and the
        // worst body of them all, so that every process decides alike.
        // The references a process took go to every process: a body keeps the one its owner took
        // when it first saw it, wherever it goes since, as one process's table has it.
        std::string mine((4 + fresh.size()) * sizeof(double), '\0');
        const double part[4] = {energy, budget, worst, static_cast<double>(worst_id)};
        std::memcpy(mine.data(), part, sizeof part);
        if (!fresh.empty()) std::memcpy(mine.data() + sizeof part, fresh.data(), fresh.size() * sizeof(double));
        energy = budget = 0.0, worst = -1e300, worst_id = -1;
        for (const std::string& p : domain->comm().all_gather(mine)) {
            std::vector<double> q(p.size() / sizeof(double));
            std::memcpy(q.data(), p.data(), p.size());
            energy += q[0], budget += q[1];
            if (q[3] >= 0.0 && (q[2] > worst || worst_id < 0)) worst = q[2], worst_id = static_cast<int>(q[3]);
            for (std::size_t k = 4; k + 2 < q.size(); k += 3) {
                const auto id = static_cast<std::size_t>(q[k]);
                if (2 * id + 1 >= e.ref.size()) e.ref.resize(2 * id + 2, std::numeric_limits<double>::quiet_NaN());
                e.ref[2 * id] = q[k + 1], e.ref[2 * id + 1] = q[k + 2];
            }
        }
    }
    if (energy > 2.0 * budget || !std::isfinite(energy))
        throw SimulationError(fmt::format(
            "body {} at t = {:.9g} s (step {}): the energy {:.4g} J exceeds twice the budget {:.4g} J (kinetic energy "
            "when it appeared, work of gravity, what the overlaps at the start release): the run is unstable",
            worst_id, solver.time(), solver.steps(), energy, budget));
}

template RunPlan plan_run<2>(const Scene&, const Solver<2>&, bool);
template RunPlan plan_run<3>(const Scene&, const Solver<3>&, bool);
template void check_energy<2>(const Solver<2>&, EnergyBudget&);
template void check_energy<3>(const Solver<3>&, EnergyBudget&);

}  // namespace rodem
