// SPDX-License-Identifier: MIT
#include "rodem/run/simulation.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "rodem/io/state_bytes.hpp"
#include "rodem/parallel/domain.hpp"
#include "rodem/run/insert.hpp"

namespace rodem {
namespace {

/// Order of the rod axes in the hopper: largest eigenvalue of Q = <(Dim u u^T - I)/(Dim - 1)>
/// (1 aligned, 0 isotropic), its eigenvector, and the mean angle of the axis lines to the vertical;
/// over the rods (of two spheres or more) above `above`, by id.
template <int Dim>
std::string orientation_row(const Bodies<Dim>& b, const Domain<Dim>* domain, double t, double above) {
    using Mat = Eigen::Matrix<double, Dim, Dim>;
    using Vec = typename Space<Dim>::Vec;
    std::vector<std::pair<int, Vec>> axes;
    for (int i = 0; i < b.n_bodies(); ++i)
        if (!b.fixed[i] && b.shape[i].N >= 2 && b.x[i][Dim - 1] > above) axes.push_back({b.id[i], b.axis(i)});
    if (domain) axes = domain->all_by_id(axes);
    Mat q = Mat::Zero();
    double angle = 0.0;
    for (const auto& [id, u] : axes) {
        q += (Dim * u * u.transpose() - Mat::Identity()) / (Dim - 1.0);
        angle += std::acos(std::min(1.0, std::abs(u[Dim - 1]))) * 180.0 / std::numbers::pi;
    }
    const auto n = static_cast<int>(axes.size());
    if (n == 0) return fmt::format("{:.9g},0,0,0,0,0,0\n", t);
    q /= n;
    Eigen::SelfAdjointEigenSolver<Mat> es(q);
    const Eigen::Vector3d dir = Space<Dim>::xyz(es.eigenvectors().col(Dim - 1)).cwiseAbs();
    return fmt::format("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", t, n, es.eigenvalues()[Dim - 1], dir[0], dir[1],
                       dir[2], angle / n);
}

/// The scene, checked for its size before a solver is built from it.
Scene checked(Scene scene, bool force) {
    check_scene_size(scene, force);
    return scene;
}

/// The SceneError of a guard's SimulationError ("body ID at t = T s (step K): problem") in a
/// fresh run: the body named by its rod, or by the source that poured it at step 0.
template <int Dim>
SceneError first_step_error(const Simulation<Dim>& sim, const std::string& what) {
    const Scene& scene = sim.scene();
    long id = -1;
    int used = 0;
    if (std::sscanf(what.c_str(), "body %ld at t = %*s s (step %*d): %n", &id, &used) < 1 || used == 0) used = 0;
    const std::string problem = what.substr(static_cast<std::size_t>(used));
    const std::string when = fmt::format("the run would stop at step {} (t = {:.6g} s): ", sim.solver().steps(),
                                         sim.solver().time());
    const auto n_rods = static_cast<long>(scene.rods.size());
    if (id >= 0 && id < n_rods)
        return SceneError(fmt::format("{}:{}: rod[{}]: {}{}", scene.path, scene.rods[id].line, id, when, problem));
    long first = n_rods;  // (the sources pour at step 0 in order, ids counting on from the rods)
    for (std::size_t k = 0; k < scene.sources.size() && id >= 0; ++k) {
        const long n = sim.state().sources[k].inserted;
        if (id < first + n)
            return SceneError(fmt::format("{}:{}: source[{}]: the rod it poured as body {}: {}{}", scene.path,
                                          scene.sources[k].line, k, id, when, problem));
        first += n;
    }
    return SceneError(fmt::format("{}:{}: simulation: {}{}", scene.path, scene.simulation.line, when, what));
}

}  // namespace

template <int Dim>
RunPlan check_first_step(const Scene& scene, bool force) {
    Simulation<Dim> sim(scene, force);
    try {
        sim.start();
        sim.advance(1);
    } catch (const SimulationError& e) {
        throw first_step_error(sim, e.what());
    }
    return sim.plan();
}

// The solver's optional speed bound stays off (a body that falls or is thrown freely is no
// instability): the energy budget guards instead.
template <int Dim>
Simulation<Dim>::Simulation(Scene scene, bool force)
    : scene_(checked(std::move(scene), force)),
      solver_(std::make_unique<Solver<Dim>>(scene_)),
      plan_(plan_run(scene_, *solver_, force)) {
    for (const auto& src : scene_.sources) st_.sources.push_back({Rng(src.seed), 0, 0, 0});
    stats_stride_ = stride(scene_.output.stats_every);
}

namespace {
// RunPlan field by field (built_facts): equal plans give equal bytes.
template <class Io, class Plan>
void plan_fields(Io&& io, Plan& p) {
    io(p.dimension), io(p.dt), io(p.stability_limit), io(p.contact_time_min), io(p.duration), io(p.steps);
    io(p.bodies), io(p.spheres), io(p.bodies_max), io(p.spheres_max), io(p.output_bytes), io(p.memory_bytes);
    io(p.max_overlap);
}
std::string_view constants_of(std::string_view facts) {
    ByteReader r{facts, 0};
    std::uint64_t n = 0;
    r.get(n);
    r.need(n);
    return facts.substr(r.pos, n);
}
RunPlan plan_of(std::string_view facts) {
    ByteReader r{facts, 0};
    std::uint64_t n = 0;
    r.get(n);
    r.pos += n;
    RunPlan p;
    plan_fields([&](auto& v) { r.get(v); }, p);
    return p;
}
}  // namespace

template <int Dim>
Simulation<Dim>::Simulation(Scene scene, bool force, std::string_view facts)
    : scene_(checked(std::move(scene), force)),
      solver_(std::make_unique<Solver<Dim>>(scene_, constants_of(facts))),
      plan_(plan_of(facts)) {
    for (const auto& src : scene_.sources) st_.sources.push_back({Rng(src.seed), 0, 0, 0});
    stats_stride_ = stride(scene_.output.stats_every);
}

template <int Dim>
std::string Simulation<Dim>::built_facts() const {
    ByteWriter w;
    const std::string constants = solver_->built_constants();
    w.put(static_cast<std::uint64_t>(constants.size()));
    w.bytes += constants;
    RunPlan p = plan_;
    plan_fields([&](const auto& v) { w.put(v); }, p);
    return w.bytes;
}

template <int Dim>
void Simulation<Dim>::restore(const std::string& path, long n_steps) {
    restore_checkpoint(path, scene_, n_steps, *solver_, st_);
    restarted_ = true;
}

template <int Dim>
void Simulation<Dim>::restore_bytes(std::string_view file, const std::string& path, long n_steps) {
    restore_checkpoint_bytes(file, path, scene_, n_steps, *solver_, st_);
    restarted_ = true;
}

template <int Dim>
long Simulation<Dim>::stride(double every_s) const {
    return every_s > 0.0 ? std::max(1L, std::lround(every_s / solver_->dt())) : 0L;
}

template <int Dim>
int Simulation<Dim>::in_hopper() const {
    long n = 0;
    const auto& b = solver_->bodies();
    for (int i : b.mobile) n += b.x[i][Dim - 1] > scene_.output.outlet_height;
    if (const auto* domain = solver_->domain()) n = domain->comm().sum(n);
    return static_cast<int>(n);
}

template <int Dim>
void Simulation<Dim>::start() {
    if (!restarted_) after_step(true);
    st_.energy.overlap = plan_.max_overlap;
    check_energy(*solver_, st_.energy);  // (the references of the bodies present now)
}

template <int Dim>
void Simulation<Dim>::advance(long target) {
    while (solver_->steps() < target) {
        solver_->step();
        if (solver_->steps() % energy_every == 0 || solver_->steps() == target) check_energy(*solver_, st_.energy);
        after_step(false);
    }
}

template <int Dim>
void Simulation<Dim>::after_step(bool first) {
    if (std::isfinite(scene_.simulation.sink) && !first) sink();
    for (std::size_t k = 0; k < scene_.sources.size(); ++k) pour(*solver_, scene_.sources[k], st_.sources[k]);
    if (stats_stride_ > 0 && solver_->steps() % stats_stride_ == 0) stats_row();
    for (auto* o : observers_) o->after_step(*this, first);
}

template <int Dim>
void Simulation<Dim>::sink() {
    auto& b = solver_->bodies();
    std::vector<int> gone;
    std::vector<std::pair<int, double>> masses;  // (id, mass), in id order
    for (int i : b.mobile)
        if (b.x[i][Dim - 1] < scene_.simulation.sink) gone.push_back(i), masses.push_back({b.id[i], b.mass[i]});
    if (const auto* domain = solver_->domain()) masses = domain->all_by_id(masses);
    // Summed in id order: the same bits on any number of processes.
    for (const auto& [id, m] : masses) st_.discharged_mass += m, ++st_.discharged_count;
    solver_->remove_bodies(gone);  // may empty the system: the solver handles zero bodies
}

template <int Dim>
void Simulation<Dim>::stats_row() {
    const double t = solver_->time();
    const double rate =
        st_.have_stats && t > st_.last_stats_t ? (st_.discharged_mass - st_.last_stats_mass) / (t - st_.last_stats_t) : 0.0;
    st_.discharge_rows +=
        fmt::format("{:.9g},{:.9g},{},{},{:.9g}\n", t, st_.discharged_mass, st_.discharged_count, in_hopper(), rate);
    st_.orientation_rows += orientation_row(solver_->bodies(), solver_->domain(), t, scene_.output.outlet_height);
    st_.last_stats_t = t, st_.last_stats_mass = st_.discharged_mass, st_.have_stats = true;
}

template class Simulation<2>;
template class Simulation<3>;
template RunPlan check_first_step<2>(const Scene&, bool);
template RunPlan check_first_step<3>(const Scene&, bool);

}  // namespace rodem
