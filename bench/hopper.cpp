// SPDX-License-Identifier: MIT
// hopper: the 3D hopper of data/hopper_3d.toml (scaled like `rodem run --scale`) packed with
// rods at several sizes and rod models, 1 vs 2 threads (bench/README.md: "hopper" and "models").
//
// For each model and size: the hopper is packed with a jittered log pile (bench/hopper_scene.hpp)
// and settles under gravity for `settle` simulated seconds (not timed; cached in state_dir when
// given), then `repeats` rounds each run one timed block of `steps` steps per bed and thread
// count, beds and thread counts alternating in this process (each block from the bed's same
// saved state, so every block times the same work; a slow spell of the shared host falls on
// every size alike instead of on whichever size was running).
// Reports sphere-steps/s, rod-steps/s, ns per sphere-step and per rod-step (medians of the
// blocks), the 2T/1T speed-up (median of the per-repeat ratios) and the wall time per rod per
// simulated second (ns per rod-step / dt: what a model's time step costs as well), and the resident
// memory each bed adds per sphere (measured when the bed is set up, before the timing).
//
//   bench_hopper sizes=1000,10000,100000 repeats=3 csv=results/bench/hopper.csv
//   bench_hopper rods=1500 length_d=3 models=bumpy,superposed:0.5,superposed:0.75,spherocylinder csv=...
// Keys: sizes (spheres; comma list), rods (> 0: this many rods whatever the model, overrides
// sizes), models (comma list: superposed, superposed:ALPHA, bumpy, spherocylinder), length_d
// (L/d; default the scene's), settle [s] (0.08: longest settle), settle_min [s] (0.01), settle_ke
// (0.003: the settle ends once the mean KE per rod < settle_ke m g d), steps (0 = auto: a block
// of about block_s seconds, at least min_steps = 50), block_s (1.0), repeats (3), threads (2),
// settle_threads (1), settle_spc (10: steps per contact while settling), open (1: the outlet opens when the timing
// starts and rods below the sink are removed; default 0, closed hopper), seed (7), toml,
// set (overrides as for rodem run --set, separated by ';'), state_dir (cache of settled states),
// csv (written whole at the end: temporary file + rename).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "common.hpp"
#include "hopper_scene.hpp"

using namespace rodem;
using bench::median;
using bench::set_threads;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string p; std::getline(ss, p, sep);)
        if (!p.empty()) out.push_back(p);
    return out;
}


std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

struct Block {
    double wall = 0.0;
    double sphere_steps = 0.0, rod_steps = 0.0;
    long steps = 0, builds = 0;
};

/// The command line's keys (see the header).
struct Options {
    std::vector<long> sizes;
    long rods_fixed = 0;
    std::vector<std::string> models;
    // Settle: at least settle_min and at most settle simulated seconds, stopping once the mean
    // kinetic energy per rod is below settle_ke m g d (m, d of the first rod); bigger beds are
    // taller and take longer to come to rest. At 0.1 m g d the 1e5 bed was timed still
    // compacting (0.41 active contacts per sphere against 0.69 at rest, 0.76 in the 1e4 bed):
    // cheaper per step, so its size comparison flattered it. At 0.01 the 1e5 bed still
    // rearranges (sticking contacts ring on their undamped tangential springs: 15 neighbour
    // builds per 1000 steps, each step 1.1-1.25x dearer); at 0.003 every size is at rest.
    double settle = 0.08, settle_min = 0.01, settle_ke = 0.003, settle_spc = 10.0, block_s = 1.0;
    long min_steps = 50, steps = 0;
    int repeats = 3, max_threads = 2, settle_threads = 1;
    bool open = false;
    std::string state_dir, csv;
    bench::HopperOptions base;

    explicit Options(const bench::Args& args) {
        for (const auto& s : split(args.str("sizes", args.str("spheres", "1000,10000,100000")), ','))
            sizes.push_back(std::stol(s));
        rods_fixed = args.integer("rods", 0);
        if (rods_fixed > 0) sizes = {0};
        models = split(args.str("models", "superposed"), ',');
        settle = args.num("settle", 0.08);
        settle_min = std::min(settle, args.num("settle_min", 0.01));
        settle_ke = args.num("settle_ke", 0.003);
        min_steps = args.integer("min_steps", 50);
        settle_spc = args.num("settle_spc", 10.0);
        steps = args.integer("steps", 0);
        block_s = args.num("block_s", 1.0);
        repeats = static_cast<int>(args.integer("repeats", 3));
        max_threads = static_cast<int>(args.integer("threads", 2));
        settle_threads = static_cast<int>(args.integer("settle_threads", 1));
        open = args.integer("open", 0) != 0;
        state_dir = args.str("state_dir", "");
        csv = args.str("csv", "");
        base.toml = args.str("toml", base.toml);
        base.length_d = args.num("length_d", 0.0);
        base.seed = static_cast<std::uint64_t>(args.integer("seed", 7));
        base.open = open;
        base.overrides = split(args.str("set", ""), ';');
    }
};

/// One bed (model x size), prepared once; its timed blocks alternate with the other beds'.
struct Case {
    std::string model;
    bench::HopperBed bed;
    std::unique_ptr<Solver<3>> solver;
    double settle_wall = 0.0;
    double bytes = 0.0;  ///< resident memory the bed added (solver, lists, scene) [bytes]
    long n_rods = 0, n_sph = 0;  ///< at the start (a discharge removes rods)
    long steps = 0;
    std::string timed_start;
    std::vector<std::vector<Block>> blocks;
    bool failed = false;
};

struct Summary {
    std::string model;
    long spheres;
    double ns1, speedup;
};

double length_d(const bench::HopperBed& bed) {
    return (bed.model.model == RodModel::spherocylinder ? bed.model.length
                                                        : (bed.model.spheres - 1) * bed.model.spacing) /
           bed.scene.rods.front().diameter;
}

/// An open hopper discharges: rods below the sink are removed.
void discharge(Case& c) {
    auto& b = c.solver->bodies();
    std::vector<int> gone;
    for (int i : b.mobile)
        if (b.x[i][2] < c.bed.sink) gone.push_back(i);
    if (!gone.empty()) c.solver->remove_bodies(gone);
}

/// n steps of bed c, timed (an open hopper: the steps alone, not the removals).
Block run_block(Case& c, long n, bool open) {
    Solver<3>& solver = *c.solver;
    Block blk;
    const long b0 = solver.neighbors().n_builds;
    if (open) {
        for (long i = 0; i < n; ++i) {
            blk.sphere_steps += solver.bodies().n_spheres();
            blk.rod_steps += solver.bodies().n_bodies();
            const double t0 = bench::now_s();
            solver.step();
            blk.wall += bench::now_s() - t0;
            discharge(c);
        }
    } else {
        const double t0 = bench::now_s();
        for (long i = 0; i < n; ++i) solver.step();
        blk.wall = bench::now_s() - t0;
        blk.sphere_steps = static_cast<double>(n) * solver.bodies().n_spheres();
        blk.rod_steps = static_cast<double>(n) * solver.bodies().n_bodies();
    }
    blk.steps = n;
    blk.builds = solver.neighbors().n_builds - b0;
    return blk;
}

/// Where the settled state of a bed is cached ("" without a state_dir): the scene is a pure
/// function of the options, the state of the scene.
std::string cache_path(const Options& o, const bench::HopperOptions& opt, long size, long n_sph) {
    if (o.state_dir.empty()) return "";
    std::string key = read_text(opt.toml);
    for (const auto& ov : opt.overrides) key += "\n" + ov;
    key += fmt::format("\n{}|{}|{}|{:.17g}|{}|{}|{:.17g}|{:.17g}|{:.17g}|{}", opt.model, size, o.rods_fixed, opt.length_d,
                       opt.seed, o.settle_spc, o.settle, o.settle_min, o.settle_ke, n_sph);
    std::string safe = opt.model;
    std::replace(safe.begin(), safe.end(), ':', '_');
    return fmt::format("{}/hopper_{}_{}_{:016x}.state", o.state_dir, safe, n_sph, std::hash<std::string>{}(key));
}

// The settle runs on a coarser time step (settle_spc steps per contact; the state then carries
// on at the scene's dt): only where the rods come to rest matters, not how. A packed bed of
// strongly overlapping spheres (alpha = 0.75) is too stiff for it: on an overlap abort the
// settle starts again at twice the steps per contact.
void settle_bed(Case& c, const Options& o) {
    const bench::HopperBed& bed = c.bed;
    for (double spc = std::min(o.settle_spc, bed.scene.simulation.steps_per_contact);; spc *= 2.0) {
        Scene coarse = bed.scene;
        coarse.simulation.time_step = 0.0;
        coarse.simulation.steps_per_contact = spc;
        Solver<3> settler(coarse);
        const double dt_s = settler.dt();
        const long max_steps = std::lround(o.settle / dt_s), min_steps_settle = std::lround(o.settle_min / dt_s);
        set_threads(o.settle_threads);
        const auto& B = settler.bodies();
        const double mgd = B.mass[0] * 9.81 * bed.scene.rods.front().diameter;
        auto ke_ratio = [&] { return settler.kinetic_energy() / (std::max(1, B.n_bodies()) * mgd); };
        const double t0 = bench::now_s();
        long i = 0;
        try {
            for (; i < max_steps; ++i) {
                if (i >= min_steps_settle && i % 50 == 0 && ke_ratio() < o.settle_ke) break;
                settler.step();
            }
        } catch (const SimulationError& e) {
            if (spc >= bed.scene.simulation.steps_per_contact) throw;
            fmt::print("  settle at {:g} steps per contact failed ({}); again at {:g}\n", spc, e.what(), 2 * spc);
            continue;
        }
        c.settle_wall = bench::now_s() - t0;
        fmt::print("  settled {} steps of {:.3g} s ({:.3g} s) in {:.1f} s wall: KE per rod {:.3g} m g d, {} "
                   "active contacts\n",
                   i, dt_s, settler.time(), c.settle_wall, ke_ratio(), settler.n_active_contacts());
        c.solver->load_state(settler.save_state());
        return;
    }
}

/// The bed settled: loaded from the cache, or settled and then cached.
void settled(Case& c, const Options& o, const std::string& cache) {
    const double dt = c.solver->dt();
    if (!cache.empty() && std::filesystem::exists(cache)) {
        try {
            c.solver->load_state(read_text(cache));
            fmt::print("  settled state loaded from {}\n", cache);
            return;
        } catch (const std::exception& e) {
            fmt::print("  cached state {} not usable ({}); settling again\n", cache, e.what());
            c.solver = std::make_unique<Solver<3>>(c.bed.scene);
        }
    }
    settle_bed(c, o);
    c.solver->set_time_step(dt);
    if (!cache.empty()) {
        bench::write_whole(cache, c.solver->save_state());
    }
}

/// Block length: explicit, or about block_s seconds at one thread (probe blocks of 10 steps for
/// at least 0.1 s estimate the step time).
long block_steps(Case& c, const Options& o) {
    if (o.steps > 0) return o.steps;
    set_threads(1);
    double wall = 0.0;
    long n = 0;
    while (wall < 0.1 * o.block_s || n < 20) {
        wall += run_block(c, 10, o.open).wall;
        n += 10;
    }
    return std::max(o.min_steps, static_cast<long>(o.block_s / (wall / static_cast<double>(n))));
}

/// Bed `model` x `size` built, settled (or loaded from the cache) and its block length chosen.
Case prepare(const Options& o, const std::string& model, long size) {
    bench::HopperOptions opt = o.base;
    opt.model = model;
    opt.spheres = size;
    opt.rods = o.rods_fixed;
    Case c;
    c.model = model;
    const double resident_before = bench::resident_bytes();
    c.bed = bench::make_hopper_bed(opt);
    bench::HopperBed& bed = c.bed;
    c.solver = std::make_unique<Solver<3>>(bed.scene);
    c.n_rods = c.solver->bodies().n_bodies();
    c.n_sph = c.solver->bodies().n_spheres();
    fmt::print("hopper ({}, alpha {:.3f}, N = {}, L/d = {:.3g}): {} rods, {} spheres, --scale {:.4g}, dt = {:.4g} s, "
               "settle {:.3g}-{:.3g} s{}\n",
               model, bed.model.alpha, bed.model.spheres, length_d(bed), c.n_rods, c.n_sph, bed.scale, c.solver->dt(),
               o.settle_min, o.settle, o.open ? ", outlet opens after it" : "");
    std::fflush(stdout);
    settled(c, o, cache_path(o, opt, size, c.n_sph));
    // Open: the same state in a solver whose outlet plate goes now.
    if (o.open && bed.plate >= 0) {
        const std::string state = c.solver->save_state();
        bed.scene.walls[bed.plate].remove_at = c.solver->time();
        c.solver = std::make_unique<Solver<3>>(bed.scene);
        c.solver->load_state(state);
    }
    c.steps = block_steps(c, o);
    // Every timed block starts from this state: successive blocks of a discharging or settling
    // hopper do not do the same work, and the later thread counts would always get the later
    // (here lighter or heavier) intervals.
    c.timed_start = c.solver->save_state();
    // (Measured after the probe blocks: the lists are built; the saved state is the benchmark's
    // own, not the bed's.)
    c.bytes = bench::resident_bytes() - resident_before - static_cast<double>(c.timed_start.capacity());
    fmt::print("  memory: {:.0f} bytes per sphere ({:.1f} MB resident for the bed)\n",
               c.bytes / static_cast<double>(c.n_sph), c.bytes * 1e-6);
    c.blocks.resize(o.max_threads + 1);
    return c;
}

// The timed blocks: each repeat runs every bed at every thread count in turn, so that a slow
// spell of this shared host falls on all sizes (models) alike, not on one of them.
void time_blocks(std::vector<Case>& cases, const Options& o, std::vector<std::string>& failures) {
    for (int rep = 0; rep < o.repeats; ++rep)
        for (Case& c : cases)
            for (int th = 1; th <= o.max_threads && !c.failed; ++th) try {
                set_threads(th);
                c.solver->load_state(c.timed_start);
                c.blocks[th].push_back(run_block(c, c.steps, o.open));
            } catch (const SimulationError& e) {
                fmt::print("  {} ({} spheres): UNSTABLE at the scene's time step: {}\n", c.model,
                           c.solver->bodies().n_spheres(), e.what());
                c.failed = true;
                failures.push_back(c.model);
            }
}

/// Bed c's results: printed, one CSV row per thread count, and its summary.
void report(const Case& c, const Options& o, std::string& rows, std::vector<Summary>& summary) {
    const Solver<3>& solver = *c.solver;
    const double dt = solver.dt();
    const long listed = static_cast<long>(solver.neighbors().pairs.size());
    const int active = solver.n_active_contacts();
    const double per_sphere = static_cast<double>(listed) / std::max(1, solver.bodies().n_spheres());
    fmt::print("  after {} steps: {} rods, {} listed pairs ({:.2f} per sphere), {} active contacts, KE {:.3g} J\n",
               solver.steps(), solver.bodies().n_bodies(), listed, per_sphere, active, solver.kinetic_energy());
    fmt::print("  {:>7} {:>6} {:>9} {:>14} {:>13} {:>9} {:>9} {:>13} {:>8}\n", "threads", "steps", "median_s",
               "sphere-steps/s", "rod-steps/s", "ns/sph-st", "ns/rod-st", "s/rod/sim-s", "2T/1T");
    for (int th = 1; th <= o.max_threads; ++th) {
        std::vector<double> t, ss, rs, ratio;
        long builds = 0, st = 0;
        for (int rep = 0; rep < o.repeats; ++rep) {
            const Block& b = c.blocks[th][rep];
            const Block& one = c.blocks[1][rep];
            t.push_back(b.wall);
            ss.push_back(b.sphere_steps / b.wall);
            rs.push_back(b.rod_steps / b.wall);
            ratio.push_back(one.wall / b.wall * (b.sphere_steps / one.sphere_steps));  // rate ratio
            builds += b.builds, st += b.steps;
        }
        const double sps = median(ss), rps = median(rs), sp = median(ratio);
        const double ns_s = 1e9 / sps, ns_r = 1e9 / rps;
        const double per_sim = ns_r * 1e-9 / dt;
        fmt::print("  {:>7} {:>6} {:>9.4f} {:>14.4g} {:>13.4g} {:>9.1f} {:>9.1f} {:>13.4g} {:>8.3f}\n", th, c.steps,
                   median(t), sps, rps, ns_s, ns_r, per_sim, sp);
        rows += fmt::format(
            "{},{:.4f},{},{:.4g},{},{},{:.6g},{},{},{},{},{:.6g},{:.6f},{:.6g},{:.6g},{:.4f},{:.4f},{:.6g},{:.4f},{},{:.4f},"
            "{:.4f},{:.3f},{:.0f}\n",
            c.model, c.bed.model.alpha, c.bed.model.spheres, length_d(c.bed), c.n_rods, c.n_sph, c.bed.scale,
            o.open ? 1 : 0, th, c.steps, o.repeats, dt, median(t), sps, rps, ns_s, ns_r, per_sim, sp, active, per_sphere,
            1000.0 * static_cast<double>(builds) / static_cast<double>(st), c.settle_wall,
            c.bytes / static_cast<double>(c.n_sph));
        if (th == 1) summary.push_back({c.model, c.n_sph, ns_s, 1.0});
        if (th == o.max_threads && th > 1) summary.back().speedup = sp;
    }
    std::fflush(stdout);
}

/// Flatness over sizes and the speed-up of the most threads, per model.
void print_targets(const Options& o, const std::vector<Summary>& summary) {
    for (const auto& model : o.models) {
        double lo = 1e300, hi = 0.0;
        std::string sp;
        int n = 0;
        for (const auto& s : summary)
            if (s.model == model) {
                lo = std::min(lo, s.ns1), hi = std::max(hi, s.ns1), ++n;
                sp += fmt::format("{}{:.2f}x ({} spheres)", sp.empty() ? "" : ", ", s.speedup, s.spheres);
            }
        if (n >= 2)
            fmt::print("{}: ns per sphere-step (1 thread) from {:.1f} to {:.1f}: spread {:.0f} % (target <= 25 %: {})\n", model,
                       lo, hi, 100.0 * (hi / lo - 1.0), hi / lo - 1.0 <= 0.25 ? "met" : "missed");
        if (o.max_threads > 1) fmt::print("{}: {} threads / 1 thread: {} (target >= 1.7x)\n", model, o.max_threads, sp);
    }
}

}  // namespace

int main(int argc, char** argv) try {
    const Options o{bench::Args(argc, argv)};
    std::vector<std::string> failures;
    std::vector<Case> cases;
    for (const auto& model : o.models)
        for (long size : o.sizes) try {
            cases.push_back(prepare(o, model, size));
        } catch (const SimulationError& e) {
            // A model the scene's time step cannot carry: reported, no row, the others go on.
            fmt::print("  {} ({} spheres): UNSTABLE at the scene's time step: {}\n", model, size, e.what());
            failures.push_back(model);
        }
    time_blocks(cases, o, failures);
    const std::string header =
        "model,alpha,spheres_per_rod,length_d,rods,spheres,scale,open,threads,steps,repeats,dt_s,median_s,"
        "sphere_steps_per_s,rod_steps_per_s,ns_per_sphere_step,ns_per_rod_step,wall_s_per_rod_per_sim_s,"
        "speedup_vs_1,active_contacts,listed_pairs_per_sphere,neighbor_builds_per_1000_steps,settle_wall_s,bytes_per_sphere";
    std::string rows;
    std::vector<Summary> summary;
    for (const Case& c : cases)
        if (!c.failed) report(c, o, rows, summary);
    if (!o.csv.empty()) bench::write_whole(o.csv, header + "\n" + rows);
    print_targets(o, summary);
    for (const auto& f : failures) fmt::print("{}: failed (unstable), see above\n", f);
    return failures.empty() ? 0 : 3;
} catch (const std::exception& e) {
    std::cerr << "bench_hopper: " << e.what() << '\n';
    return 1;
}
