// SPDX-License-Identifier: MIT
// micro: Google Benchmark micro-benchmarks of the pieces of a step (bench/README.md).
//   - one normal contact force: LinearDashpot::force, Hertz::force (inputs cycle through 4096
//     precomputed overlaps/rates, 90 % inside the window, 10 % at onset/end, so the branches are
//     mixed as in a bed);
//   - one tangential force: CundallStrack::force (springs cycle through 4096 contacts, a mix of
//     sticking and sliding);
//   - one neighbour rebuild: NeighborList<3>::build of the packed hopper bed (bench/hopper_scene.hpp)
//     of about RODEM_MICRO_SPHERES spheres (default 10000), into a list kept between iterations
//     (buffers warm, histories carried, as in a run), searched by rods (/1) and by spheres (/0);
//     counters: pairs, ns per sphere;
//   - one integration step: Solver<3>::step on the same bed after a short settle, at 1 and 2
//     threads; counters: time per body-step and per sphere-step.
//
//   bench_micro --benchmark_out=results/bench/micro.csv --benchmark_out_format=csv
// Environment: RODEM_MICRO_SPHERES (10000), RODEM_MICRO_SETTLE_STEPS (2000), RODEM_HOPPER_TOML.
#include <benchmark/benchmark.h>

#include "rodem/team.hpp"

#include <cstdlib>
#include <memory>
#include <random>
#include <string>

#include "hopper_scene.hpp"
#include "rodem/contact/hertz.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/contact/tangential.hpp"
#include "rodem/neighbor/neighbor_list.hpp"
#include "rodem/solver.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace rodem;

namespace {

constexpr int kInputs = 4096;  // power of two

/// Google Benchmark 1.7's CSV reporter needs every run to carry the same counters (the first
/// run's set is the header): each benchmark sets all of them, 0 where they do not apply.
void counters(benchmark::State& state, double spheres = 0, double bodies = 0, double pairs = 0, double wall_pairs = 0,
              double threads = 1, double active = 0, double builds_per_step = 0) {
    using C = benchmark::Counter;
    const auto inv = C::kIsIterationInvariantRate | C::kInvert;
    state.counters["threads"] = threads;
    state.counters["bodies"] = bodies;
    state.counters["spheres"] = spheres;
    state.counters["pairs"] = pairs;
    state.counters["wall_pairs"] = wall_pairs;
    state.counters["active_contacts"] = active;
    state.counters["builds_per_step"] = builds_per_step;
    // Time per body and per sphere (seconds; the benchmark's own time, CPU or real).
    state.counters["per_body"] = bodies > 0 ? C(bodies, inv) : C(0.0);
    state.counters["per_sphere"] = spheres > 0 ? C(spheres, inv) : C(0.0);
}

long env_long(const char* name, long def) {
    const char* v = std::getenv(name);
    return v && *v ? std::atol(v) : def;
}

struct NormalInputs {
    std::vector<double> delta, delta_dot;
    double dt, m_eff, r_star;
};

/// Overlaps around delta0 with rates of typical impact size; every tenth entry sits at the
/// window's edge (contact opening or closing inside the step).
NormalInputs normal_inputs(double delta0, double v0, double dt, double m_eff, double r_star) {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    NormalInputs in{{}, {}, dt, m_eff, r_star};
    for (int i = 0; i < kInputs; ++i) {
        const double vd = v0 * u(rng);
        const double d = (i % 10 == 0) ? 0.25 * std::abs(vd) * dt * u(rng) : delta0 * (1.0 + 0.9 * u(rng));
        in.delta.push_back(d);
        in.delta_dot.push_back(vd);
    }
    return in;
}

/// Times law.force over a ring of precomputed inputs (so the branch pattern is not one value's).
template <class Law>
void time_normal_law(benchmark::State& state, const Law& law, const NormalInputs& in) {
    int i = 0;
    for (auto _ : state) {
        const NormalResult r = law.force(in.delta[i], in.delta_dot[i], in.dt, in.m_eff, in.r_star);
        benchmark::DoNotOptimize(r);
        i = (i + 1) & (kInputs - 1);
    }
    state.SetItemsProcessed(state.iterations());
    counters(state);
}

void BM_LinearDashpot_force(benchmark::State& state) {
    // The hopper's contact: k_n = 2e3 N/m, e = 0.3, rod mass ~2e-5 kg, dt ~5e-6 s.
    time_normal_law(state, LinearDashpot::from_restitution(2.0e3, 0.3),
                    normal_inputs(1e-6, 0.05, 5e-6, 1e-5, 0.375e-3));
}
BENCHMARK(BM_LinearDashpot_force);

void BM_Hertz_force(benchmark::State& state) {
    // The rod silo's material: E = 1e7 Pa, nu = 0.3 (E* = E / (2 (1 - nu^2))), e = 0.5.
    const double e_star = 1.0e7 / (2.0 * (1.0 - 0.09));
    time_normal_law(state, Hertz::from_restitution(e_star, 0.5), normal_inputs(2e-6, 0.05, 5e-6, 1e-6, 0.25e-3));
}
BENCHMARK(BM_Hertz_force);

void BM_CundallStrack_force(benchmark::State& state) {
    using V = Eigen::Vector3d;
    std::mt19937_64 rng(43);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<V> xi(kInputs), n(kInputs), vt(kInputs);
    std::vector<double> fn(kInputs);
    for (int k = 0; k < kInputs; ++k) {
        n[k] = V(u(rng), u(rng), u(rng)).normalized();
        const V t = V(u(rng), u(rng), u(rng));
        vt[k] = 0.05 * (t - t.dot(n[k]) * n[k]);
        xi[k] = 1e-7 * V(u(rng), u(rng), u(rng));
        fn[k] = 2e-3 * (1.0 + 0.5 * u(rng));  // mu f_n ~ 1e-3 N vs k_t |xi| ~ 6e-4..6e-3 N: both regimes
    }
    const double k_t = 2.0 / 7.0 * 2.0e3, gamma_t = 0.0, mu = 0.5, dt = 5e-6;
    int i = 0;
    for (auto _ : state) {
        V f = CundallStrack::force(xi[i], n[i], vt[i], vt[i], k_t, gamma_t, mu, fn[i], dt, 1.0);
        benchmark::DoNotOptimize(f);
        if ((i & 511) == 0) xi[i] = 1e-7 * n[(i + 1) & (kInputs - 1)].cross(n[i]);  // keep some sticking
        i = (i + 1) & (kInputs - 1);
    }
    state.SetItemsProcessed(state.iterations());
    counters(state);
}
BENCHMARK(BM_CundallStrack_force);

/// The packed hopper bed, built and settled once for the neighbour and step benchmarks.
Solver<3>& bed() {
    static std::unique_ptr<Solver<3>> solver = [] {
        bench::HopperOptions opt;
        if (const char* t = std::getenv("RODEM_HOPPER_TOML")) opt.toml = t;
        opt.spheres = env_long("RODEM_MICRO_SPHERES", 10000);
        const bench::HopperBed hb = bench::make_hopper_bed(opt);
        auto s = std::make_unique<Solver<3>>(hb.scene);
#ifdef _OPENMP
        omp_set_num_threads(2);
#endif
        const long settle = env_long("RODEM_MICRO_SETTLE_STEPS", 2000);
        for (long k = 0; k < settle; ++k) s->step();
        return s;
    }();
    return *solver;
}

/// Argument: NeighborList::rod_search (1: by whole rods, what the bed uses; 0: the sphere grid),
/// so the table compares the two searches on the same bed (they list the same pairs).
void BM_NeighborList_build(benchmark::State& state) {
    Solver<3>& s = bed();
    const auto& B = s.bodies();
    NeighborList<3> list;
    list.skin = s.neighbors().skin;
    list.rod_search = static_cast<int>(state.range(0));
    list.build(B, s.walls(), s.time());  // buffers allocated, histories in place
    for (auto _ : state) {
        list.build(B, s.walls(), s.time());
        benchmark::DoNotOptimize(list.pairs.data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations());
    counters(state, B.n_spheres(), B.n_bodies(), static_cast<double>(list.pairs.size()),
             static_cast<double>(list.wall_contacts.size()));
}
BENCHMARK(BM_NeighborList_build)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

/// The settled bed's state: every run of BM_Solver_step (each thread count, each repetition)
/// starts from it and times the same number of steps, so all of them time the same work (the
/// bed goes on settling: run after run on the live bed, the 2-thread runs timed a later, denser
/// stretch than the 1-thread ones, 7 352 active contacts against 3 528).
const std::string& settled_state() {
    static const std::string st = bed().save_state();
    return st;
}

void BM_Solver_step(benchmark::State& state) {
    Solver<3>& s = bed();
    s.load_state(settled_state());
#ifdef _OPENMP
    omp_set_num_threads(static_cast<int>(state.range(0)));
#endif
    const long builds0 = s.neighbors().n_builds;
    for (auto _ : state) s.step();
    const auto& B = s.bodies();
    state.SetItemsProcessed(state.iterations());
    counters(state, B.n_spheres(), B.n_bodies(), static_cast<double>(s.neighbors().pairs.size()),
             static_cast<double>(s.neighbors().wall_contacts.size()), static_cast<double>(state.range(0)),
             s.n_active_contacts(),
             static_cast<double>(s.neighbors().n_builds - builds0) /
                 static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations())));
}
BENCHMARK(BM_Solver_step)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(env_long("RODEM_MICRO_STEPS", 400))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

// The benchmarks time the thread counts they name: no run-time team sizing.
int main(int argc, char** argv) {
    rodem::TeamGovernor::adaptive_by_default = false;
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
