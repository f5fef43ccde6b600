// SPDX-License-Identifier: MIT
// Drop-and-bounce case (docs/verification.md): scene edits, Eq. 2/3, the GSL odeiv2 reference, measurement.
#include "harness/drop_bounce.hpp"

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

#ifndef RODEM_SOURCE_DIR
#define RODEM_SOURCE_DIR "."
#endif

namespace rodem::verify {
namespace {

std::string g_data_dir = std::string(RODEM_SOURCE_DIR) + "/data";

double deg(double beta_deg) { return beta_deg * std::numbers::pi / 180.0; }

/// Lowest-sphere gap above the wall in the base scene [m] (10 um in the shipped files).
double base_gap(const Scene& s) {
    const RodSpec& rod = s.rods.at(0);
    const int up = s.simulation.dimension - 1;
    double axis_norm = 0.0;
    for (double a : rod.axis) axis_norm += a * a;
    axis_norm = std::sqrt(axis_norm);
    const double L = (rod.spheres - 1) * rod.spacing;
    return rod.position[up] - 0.5 * L * std::abs(rod.axis[up]) / axis_norm - 0.5 * rod.diameter;
}

}  // namespace

void set_data_dir(const std::string& dir) { g_data_dir = dir; }

const Scene& base_scene(int dim) {
    static std::mutex mutex;
    static std::map<std::string, Scene> cache;
    const std::string path = fmt::format("{}/drop_bounce_{}d.toml", g_data_dir, dim);
    std::lock_guard lock(mutex);
    auto it = cache.find(path);
    if (it == cache.end()) it = cache.emplace(path, load_scene(path)).first;
    return it->second;
}

const char* model_name(double alpha) { return alpha == 0.0 ? "bumpy" : "superposed"; }
const char* damping_name(DampingMassKind k) {
    switch (k) {
        case DampingMassKind::contact: return "contact";
        case DampingMassKind::body: return "body";
        case DampingMassKind::isolated: return "isolated";
    }
    return "?";
}

DropGeometry geometry(const DropCase& c) {
    const Scene& base = base_scene(c.dim);
    const RodSpec& rod = base.rods.at(0);
    const MaterialSpec& mat = base.materials.at(rod.material);
    DropGeometry g{};
    g.total_length = (rod.spheres - 1) * rod.spacing + rod.diameter;
    const double d = rod.diameter;
    const double s = (1.0 - c.alpha) * d;
    // Tip-to-tip length L + d fixed: N - 1 = (L + d - d) / s, rounded where it is not whole
    // (alpha = 0.25 gives 13.33: N = 14 and a tip-to-tip length of 10.75 mm instead of 11 mm).
    const int N = 1 + static_cast<int>(std::lround((g.total_length - d) / s));
    g.shape = RodShape{N, d, s};
    g.total_length = g.shape.L() + d;
    g.rho = mat.density;
    g.thickness = base.simulation.thickness > 0.0 ? base.simulation.thickness : d;
    g.e = mat.restitution;
    g.v_in = -rod.velocity[c.dim - 1];
    g.mass = c.dim == 3 ? rod_mass_properties<3>(g.shape, g.rho, g.thickness, rod.mass_properties)
                        : rod_mass_properties<2>(g.shape, g.rho, g.thickness, rod.mass_properties);
    return g;
}

Scene make_scene(const DropCase& c) {
    Scene s = base_scene(c.dim);
    const DropGeometry g = geometry(c);
    RodSpec& rod = s.rods.at(0);
    MaterialSpec& mat = s.materials.at(rod.material);
    // The file's gap (10 um): the approach is free flight, exact in any integrator.
    const double gap = base_gap(s);
    rod.model = c.alpha == 0.0 ? RodModel::bumpy : RodModel::superposed;
    rod.spheres = g.shape.N;
    rod.spacing = g.shape.s;
    const double b = deg(c.beta_deg);
    const double up = g.shape.r() + gap + 0.5 * g.shape.L() * std::cos(b);
    rod.axis = {std::sin(b), 0.0, 0.0};
    rod.position = {0.0, 0.0, 0.0};
    rod.axis[c.dim - 1] = std::cos(b);
    rod.position[c.dim - 1] = up;
    mat.stiffness = c.k_n;
    mat.damping_mass = c.damping_mass;
    for (auto& m : s.materials) m.damping_mass = c.damping_mass;  // the solver reads the first
    s.simulation.time_step = 0.0;  // automatic: t_c(m_min) / steps_per_contact
    s.simulation.steps_per_contact = c.steps_per_contact;
    s.output.every = 0;
    return s;
}

Rebound theory(const DropCase& c) {
    const DropGeometry g = geometry(c);
    const double M = g.mass.mass, I = g.mass.inertia_perp;
    const double a = 0.5 * g.shape.L() * std::sin(deg(c.beta_deg));
    Rebound r;
    r.w = M * a * (1.0 + g.e) * g.v_in / (I + M * a * a);
    r.V = g.e * g.v_in - a * r.w;
    return r;
}

namespace {

/// The rigid rod in its plane: y = (z, theta, v_z, omega) with theta the axis angle from the
/// vertical, so the lowest sphere centre is at height z - (L/2) cos(theta), horizontal offset
/// -(L/2) sin(theta) from the centre of mass; omega > 0 lifts it.
struct OdeRod {
    double M, I, half_L, r;
    DampingMassKind damping_mass;
    LinearDashpot law;

    struct Contact {
        double delta, delta_dot, lever, m_eff;
    };
    Contact contact(const double* y) const {
        const double lever = half_L * std::sin(y[1]);
        const double h = y[0] - half_L * std::cos(y[1]);
        // docs/model.md: 1/m_eff = 1/M + (r x n)^2 / I; with n vertical, |r x n| is the horizontal lever.
        const double m_eff =
            damping_mass != DampingMassKind::body ? 1.0 / (1.0 / M + lever * lever / I) : M;
        return {r - h, -(y[2] + lever * y[3]), lever, m_eff};
    }
    /// Clipped force of the library's law; dt = 0 makes its window a point sample.
    double force(const double* y) const {
        const Contact k = contact(y);
        return law.force(k.delta, k.delta_dot, 0.0, k.m_eff, r).force;
    }
    /// The unclipped push k_n delta + gamma delta_dot: its zero while unloading ends the contact.
    double push(const double* y) const {
        const Contact k = contact(y);
        return law.k_n * k.delta + law.damping_for_restitution(k.m_eff) * k.delta_dot;
    }
    static int rhs(double, const double y[], double dydt[], void* params) {
        const auto& rod = *static_cast<const OdeRod*>(params);
        const double f = rod.force(y);
        dydt[0] = y[2];
        dydt[1] = y[3];
        dydt[2] = f / rod.M;
        dydt[3] = f * rod.half_L * std::sin(y[1]) / rod.I;
        return GSL_SUCCESS;
    }
};

struct DriverDeleter {
    void operator()(gsl_odeiv2_driver* d) const { gsl_odeiv2_driver_free(d); }
};

}  // namespace

Rebound reference_ode(const DropCase& c) {
    const DropGeometry g = geometry(c);
    const Scene& base = base_scene(c.dim);
    const MaterialSpec& mat = base.materials.at(base.rods.at(0).material);
    OdeRod rod{g.mass.mass, g.mass.inertia_perp, 0.5 * g.shape.L(), g.shape.r(), c.damping_mass,
               LinearDashpot::from_restitution(c.k_n, mat.restitution)};
    const double beta = deg(c.beta_deg);
    // Start at first touch: the free approach before it is exact and changes nothing.
    std::array<double, 4> y{rod.r + rod.half_L * std::cos(beta), beta, -g.v_in, 0.0};
    const double m_tip = rod.contact(y.data()).m_eff;
    const double t_c = rod.law.contact_time(m_tip);

    gsl_odeiv2_system sys{&OdeRod::rhs, nullptr, 4, &rod};
    // Tolerances: relative 1e-12 on each component; the absolute floor 1e-15 (m, rad, m/s) is
    // far below the smallest scale that matters (the overlap, ~1e-5 m at k_n = 2e5 N/m).
    const double eps_abs = 1e-15, eps_rel = 1e-12;
    std::unique_ptr<gsl_odeiv2_driver, DriverDeleter> driver(
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-3 * t_c, eps_abs, eps_rel));
    auto advance = [&](std::array<double, 4>& state, double t0, double t1) {
        gsl_odeiv2_driver_reset(driver.get());
        double t = t0;
        const int status = gsl_odeiv2_driver_apply(driver.get(), &t, t1, state.data());
        if (status != GSL_SUCCESS) throw std::runtime_error(fmt::format("gsl_odeiv2 failed: {}", status));
    };

    // March in slices of t_c / 200 until the push turns non-positive while unloading, then bisect
    // that slice (re-integrating from its start each time, so no step spans the clipping kink).
    const double slice = t_c / 200.0;
    double t = 0.0;
    std::array<double, 4> prev = y;
    for (int k = 0; k < 200000; ++k) {
        prev = y;
        advance(y, t, t + slice);
        if (rod.contact(y.data()).delta_dot < 0.0 && rod.push(y.data()) <= 0.0) break;
        t += slice;
        if (k == 199999) throw std::runtime_error("reference ODE: contact did not end");
    }
    double lo = 0.0, hi = slice;  // offsets from t: push > 0 at lo, <= 0 at hi
    std::array<double, 4> at_lo = prev;
    for (int it = 0; it < 80 && hi - lo > 1e-14 * t_c; ++it) {
        const double mid = 0.5 * (lo + hi);
        std::array<double, 4> ym = prev;
        if (mid > 0.0) advance(ym, t, t + mid);
        if (rod.contact(ym.data()).delta_dot < 0.0 && rod.push(ym.data()) <= 0.0)
            hi = mid;
        else
            lo = mid, at_lo = ym;
    }
    // Velocities are continuous at the end of contact; the state at lo is the rebound to round-off.
    return {at_lo[2], at_lo[3]};
}

namespace {
template <int Dim>
SimResult simulate_dim(const DropCase& c) {
    const Scene scene = make_scene(c);
    const auto t0 = std::chrono::steady_clock::now();
    Solver<Dim> solver(scene);
    // The paper's convention: dt is a fraction of the single end contact's duration (the sweep's
    // rods at beta <= 80 deg touch with one sphere at a time), not of the shorter compound one
    // the solver's automatic step also counts (a rod landing flat).
    if (c.dt_basis == DtBasis::single) solver.set_time_step(solver.contact_time_single() / c.steps_per_contact);
    SimResult r;
    r.dt = solver.dt();
    r.t_c_min = c.dt_basis == DtBasis::single ? solver.contact_time_single() : solver.contact_time_min();
    // Generous cap: approach + contact are a few hundred steps at any setting used here.
    const long max_steps = static_cast<long>(1000 * c.steps_per_contact) + 100000;
    bool touched = false;
    for (long k = 0; k < max_steps; ++k) {
        solver.step();
        const int n = solver.n_active_contacts();
        if (n > 0) {
            touched = true;
            ++r.contact_steps;
            r.max_active = std::max(r.max_active, n);
        } else if (touched) {
            // No force in this step's window: the kick just applied was the last of the contact.
            break;
        }
        if (k == max_steps - 1) throw std::runtime_error("simulate: first contact did not end");
    }
    const auto& B = solver.bodies();
    r.rebound.V = B.v[0][Dim - 1];
    // The rod turns in the x-z plane (3D) about +y, or in the x-y plane (2D) about +z; a lifted
    // lower end (at -x) is +omega_y in 3D and -omega_z in 2D.
    if constexpr (Dim == 3)
        r.rebound.w = B.w[0].y();
    else
        r.rebound.w = -B.w[0];
    if (c.full_duration)
        while (solver.time() < scene.simulation.duration) solver.step();
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.steps = solver.steps();
    return r;
}
}  // namespace

SimResult simulate(const DropCase& c) { return c.dim == 3 ? simulate_dim<3>(c) : simulate_dim<2>(c); }

Errors errors(const DropCase& c, const Rebound& sim, const Rebound& ref) {
    const DropGeometry g = geometry(c);
    Errors e;
    e.V_scaled = std::abs(sim.V - ref.V) / g.v_in;
    e.w_rel = ref.w == 0.0 ? std::numeric_limits<double>::quiet_NaN() : std::abs(sim.w - ref.w) / std::abs(ref.w);
    e.w_scaled = std::abs(sim.w - ref.w) / (2.0 * g.v_in / g.shape.L());
    return e;
}

}  // namespace rodem::verify
