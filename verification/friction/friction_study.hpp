// SPDX-License-Identifier: MIT
// Friction bumpiness study (docs/verification.md): a rod lying parallel on a fixed rod (2D) or in the
// groove between two fixed rails (3D), tilted until it slides (tilt test) or dragged along its
// axis under its weight (drag test); bumpy, superposed and spherocylinder rods; the prediction
// from static force balance on the rigid contact geometry; and the normal stiffness of two
// parallel rods pressed side by side (multiple sphere-pair contacts). Header-only: used by
// friction_study (the tables) and tests/friction_test.cpp (the reduced CTest case).
#pragma once
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "rodem/mass_properties.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

namespace rodem::friction {

constexpr double deg = std::numbers::pi / 180.0;

/// One rod model of the study: "bumpy" (s = d, alpha = 0), "superposed" (s = (1 - alpha) d) or
/// "capsule" (spherocylinder; listed at alpha = 1, the smooth limit).
struct RodModelCase {
    std::string model;
    double alpha = 0.0;
    bool capsule() const { return model == "capsule"; }
    /// Sphere spacing s [m]; 0 for the capsule (no bumps).
    double s(double d) const { return capsule() ? 0.0 : (1.0 - alpha) * d; }
    std::string label() const {
        return model == "superposed" ? fmt::format("superposed alpha={:g}", alpha) : model;
    }
};

inline std::vector<RodModelCase> study_models() {
    return {{"bumpy", 0.0},       {"superposed", 0.25}, {"superposed", 0.5},
            {"superposed", 0.75}, {"superposed", 0.9},  {"capsule", 1.0}};
}

/// Parameters of the study. Lengths in units of d where stated; times in tau = sqrt(d/g), the
/// time in which gravity moves a rod by about d (the slowest physics: slip run-away).
struct Config {
    double d = 1e-3;        ///< sphere / capsule diameter [m]
    double density = 2500;  ///< [kg/m^3]
    double g = 9.81;        ///< [m/s^2]
    /// Linear k_n [N/m]: overlaps under the rod's weight are 1e-5..1e-3 d per contact, so the
    /// rigid-geometry prediction holds to a few hundredths of a degree.
    double k_n = 100.0;
    double e = 0.7;                          ///< restitution (damps the rod on its contacts)
    double tangential_damping_ratio = 0.5;   ///< gamma_t / gamma_n (damps axial ringing)
    /// steps_per_contact = max(steps_per_contact, steps_per_sqrt_contact * sqrt(n),
    /// steps_per_contact_each * n), n the contacts holding the upper rod: the n springs and
    /// dashpots act on one body together, so its stiffest mode has omega ~ sqrt(n k_n / M): a
    /// margin on the solver's step, which counts that compound contact and suffices alone for the
    /// alpha = 0.9 tilts (within 0.03 deg, 2D and 3D; docs/design.md).
    double steps_per_contact = 20;
    double steps_per_sqrt_contact = 4;
    double steps_per_contact_each = 0.6;
    double upper_length = 4.0;   ///< L of the upper rod (distance of end centres) / d
    double overhang = 2.0;       ///< the fixed rods are longer by at least this / d at each end
    double rail_distance = 1.2;  ///< 3D: distance of the two rails' axes / d
    // Tilt test.
    double settle = 5.0;           ///< settling time at theta = 0 [tau]
    double coarse_rate = 4e-3;     ///< tilt rate of the coarse pass [rad/tau]
    double fine_rate = 2e-4;       ///< tilt rate of the fine pass [rad/tau]
    double margin_deg = 1.2;       ///< the fine pass restarts this far below the coarse slip angle
    double save_every_deg = 0.25;  ///< state checkpoints of the coarse pass
    double slip_threshold = 0.01;  ///< slip = axial displacement above this / d
    double max_tilt_deg = 85.0;
    /// Diagnostic variant: gravity g (tan theta, -1) instead of g (sin theta, -cos theta), so the
    /// normal load stays constant while the load direction tilts (same theta_c for rigid bodies;
    /// no unloading of the contacts, hence no tangential springs locked in across the axis).
    bool tilt_constant_normal = false;
    // Drag test.
    double drag_speed = 0.01;  ///< anchor speed / sqrt(g d) per bump period s/d (one period in 100 tau)
    double drag_lead_periods = 1.0;  ///< travel before averaging starts
    double drag_periods = 2.0;       ///< whole bump periods averaged
    double capsule_period = 0.5;     ///< "period" for the capsule (no bumps) / d
    double spring = 100.0;           ///< pulling-spring stiffness k_s d / W (critically damped)
};

/// Rigid contact geometry of a configuration: a = s/(2d) (axial tilt of a contact normal at the
/// groove bottom, sin phi), b = w/(2d) (3D: the rails' wedge across the axis; 0 in 2D).
struct Geometry {
    double a = 0.0, b = 0.0;
    double R() const { return std::sqrt(1.0 - b * b); }  ///< length of the normal's projection on the x-up plane
    double c(double a_) const { return std::sqrt(1.0 - b * b - a_ * a_); }  ///< vertical component
};

inline Geometry geometry(int dim, const RodModelCase& m, const Config& cfg) {
    return {0.5 * m.s(cfg.d) / cfg.d, dim == 3 ? 0.5 * cfg.rail_distance : 0.0};
}

/// Local ratio F_t/F_n of axial pull to vertical load while the upper rod's spheres slide
/// quasi-statically over the fixed ones, at axial position a_x = x/d of an upper sphere relative
/// to the fixed sphere it touches (a_x < 0: climbing). Friction mu N opposes the slip, which runs
/// along the path (tangent to both contacts of a 3D wedge), so per contact
///   F_t/F_n = (mu c/R - a_x) / (c + mu a_x/R) = tan(atan(mu/R) - atan(a_x/c)).
inline double local_force_ratio(const Geometry& g, double mu, double a_x) {
    return std::tan(std::atan(mu / g.R()) - std::atan(a_x / g.c(a_x)));
}

/// Tilt test: the rod slips when the load direction leaves the friction cone of the leading
/// contacts at the groove bottom (a_x = -a); the trailing contacts unload.
///   theta_c = atan(a/c) + atan(mu/R);  2D: atan(mu) + phi, phi = asin(s/(2d)).
inline double predicted_theta_c(const Geometry& g, double mu) {
    return std::atan(g.a / g.c(g.a)) + std::atan(mu / g.R());
}

/// The same limit if the friction force of each leading contact could also point across the axis
/// (the whole friction cone, not only the slip direction): an upper bound in 3D, equal in 2D.
///   sin(theta_c - atan(a/c)) = mu / (sqrt(1 + mu^2) R).
inline double cone_bound_theta_c(const Geometry& g, double mu) {
    return std::atan(g.a / g.c(g.a)) + std::asin(mu / (std::sqrt(1.0 + mu * mu) * g.R()));
}

/// Drag test: the quasi-static mean of the local force ratio over one bump period (the rod
/// moves at constant speed, so the time mean is the mean over a_x in [-a, a]); composite
/// Simpson's rule. Capsule (a = 0): mu/R.
inline double predicted_drag_mu_eff(const Geometry& g, double mu) {
    if (g.a == 0.0) return local_force_ratio(g, mu, 0.0);
    const int n = 2000;
    const double h = 2.0 * g.a / n;
    double sum = local_force_ratio(g, mu, -g.a) + local_force_ratio(g, mu, g.a);
    for (int k = 1; k < n; ++k) sum += (k % 2 ? 4.0 : 2.0) * local_force_ratio(g, mu, -g.a + k * h);
    return sum * h / 3.0 / (2.0 * g.a);
}

// ---------------------------------------------------------------------------------------------
// Scenes

namespace detail {
inline std::string num(double x) { return fmt::format("{:.17g}", x); }
/// A TOML vector: [axial, up] in 2D, [axial, across, up] in 3D.
inline std::string vec(int dim, double axial, double across, double up) {
    return dim == 3 ? fmt::format("[{}, {}, {}]", num(axial), num(across), num(up))
                    : fmt::format("[{}, {}]", num(axial), num(up));
}
/// One [[rod]] along the x axis: N spheres with spacing s, or a capsule of core length L (s = 0).
inline std::string rod(int dim, const std::string& model, double d, int N, double s, double L, double x, double y,
                       double up, bool fixed) {
    std::string t = "[[rod]]\nmaterial = \"rod\"\n";
    if (model == "capsule")
        t += fmt::format("model = \"spherocylinder\"\ndiameter = {}\nlength = {}\n", num(d), num(L));
    else
        t += fmt::format("model = \"{}\"\ndiameter = {}\nspheres = {}\nspacing = {}\nmass_properties = \"union\"\n",
                         model, num(d), N, num(s));
    t += fmt::format("position = {}\naxis = {}\nfixed = {}\n\n", vec(dim, x, y, up), vec(dim, 1, 0, 0),
                     fixed ? "true" : "false");
    return t;
}
inline std::string header(int dim, const Config& cfg, double mu, double g, double steps_per_contact) {
    return fmt::format(
        "[simulation]\ndimension = {}\nduration = 1.0\nsteps_per_contact = {}\ngravity = {}\n\n"
        "[[material]]\nname = \"rod\"\ndensity = {}\ncontact = \"linear\"\nstiffness = {}\nrestitution = {}\n"
        "friction = {}\ntangential_damping_ratio = {}\n\n",
        dim, num(steps_per_contact), vec(dim, 0, 0, -g), num(cfg.density), num(cfg.k_n), num(cfg.e), num(mu),
        num(cfg.tangential_damping_ratio));
}
}  // namespace detail

/// The sliding configuration of one model: the upper rod (body 0) resting in the grooves of the
/// fixed rod(s) (bodies 1, 2), placed at its elastic equilibrium under its weight, so it starts at
/// rest with unloaded tangential springs.
struct Setup {
    Scene scene;
    int dim = 2;
    Geometry geom;
    double s = 0.0;      ///< bump period [m] (0: capsule)
    int n_upper = 1;     ///< spheres of the upper rod (1: capsule)
    int n_contacts = 0;  ///< sphere-pair contacts holding the upper rod
    double mass = 0.0, weight = 0.0;  ///< of the upper rod [kg], [N]
    double overlap = 0.0;  ///< equilibrium overlap per contact [m]
    double steps_per_contact = 0.0;
};

template <int Dim>
Setup make_setup(const RodModelCase& m, double mu, const Config& cfg) {
    Setup st;
    st.dim = Dim;
    st.geom = geometry(Dim, m, cfg);
    const double d = cfg.d, s = m.s(d), w = Dim == 3 ? cfg.rail_distance * d : 0.0;
    st.s = s;
    // Upper rod and the longer fixed rods; for sphere rods the fixed ones have 2 * n_ext more
    // spheres, so an upper rod centred at x = s/2 has every sphere in a groove.
    int n_low = 1, n_ext = 0;
    double L_up = cfg.upper_length * d, L_low = L_up + 2.0 * cfg.overhang * d, x_up = 0.0;
    MassProperties mp;
    if (m.capsule()) {
        if constexpr (Dim == 3)
            mp = capsule_mass_properties_3d(d, L_up, cfg.density);
        else
            mp = capsule_mass_properties_2d(d, L_up, cfg.density, d);
    } else {
        st.n_upper = static_cast<int>(std::lround(L_up / s)) + 1;
        n_ext = static_cast<int>(std::ceil(cfg.overhang * d / s - 1e-9));
        n_low = st.n_upper + 2 * n_ext;
        L_up = (st.n_upper - 1) * s;
        L_low = (n_low - 1) * s;
        x_up = 0.5 * s;
        mp = rod_mass_properties<Dim>(RodShape{st.n_upper, d, s, 0.0}, cfg.density, d, MassModel::union_);
    }
    st.mass = mp.mass;
    st.weight = mp.mass * cfg.g;
    // Contacts per upper sphere: one per neighbouring fixed sphere (2D: 2; 3D: 2 per rail); the
    // capsule touches each fixed capsule at the two ends of the overlap interval.
    st.n_contacts = (m.capsule() ? 2 : 2 * st.n_upper) * (Dim == 3 ? 2 : 1);
    // Equilibrium: each contact carries F = W / (n cos), cos = up / (d - delta), delta = F / k_n.
    double delta = 0.0, up = 0.0;
    for (int it = 0; it < 50; ++it) {
        const double dc = d - delta;
        up = std::sqrt(dc * dc - 0.25 * s * s - 0.25 * w * w);
        delta = st.weight / (st.n_contacts * up / dc) / cfg.k_n;
    }
    st.overlap = delta;
    const std::string model = m.capsule() ? "capsule" : m.model;
    st.steps_per_contact = std::max({cfg.steps_per_contact, cfg.steps_per_sqrt_contact * std::sqrt(st.n_contacts),
                                     cfg.steps_per_contact_each * st.n_contacts});
    std::string text = detail::header(Dim, cfg, mu, cfg.g, st.steps_per_contact);
    text += detail::rod(Dim, model, d, st.n_upper, s, L_up, x_up, 0.0, up, false);
    if constexpr (Dim == 3) {
        text += detail::rod(Dim, model, d, n_low, s, L_low, 0.0, 0.5 * w, 0.0, true);
        text += detail::rod(Dim, model, d, n_low, s, L_low, 0.0, -0.5 * w, 0.0, true);
    } else {
        text += detail::rod(Dim, model, d, n_low, s, L_low, 0.0, 0.0, 0.0, true);
    }
    st.scene = load_scene_from_string(text, fmt::format("friction_{}d_{}.toml", Dim, model));
    return st;
}

/// Gravity tilted by theta about the horizontal axis across the rods: it pulls along +x.
template <int Dim>
typename Space<Dim>::Vec tilted_gravity(double g, double theta) {
    if constexpr (Dim == 3)
        return {g * std::sin(theta), 0.0, -g * std::cos(theta)};
    else
        return {g * std::sin(theta), -g * std::cos(theta)};
}

template <int Dim>
double vertical(const typename Space<Dim>::Vec& v) {
    return v[Dim - 1];
}

// ---------------------------------------------------------------------------------------------
// Tilt test

struct TiltResult {
    double theta_c = NAN;       ///< [rad] measured critical angle (fine pass)
    double theta_coarse = NAN;  ///< [rad] slip angle of the coarse pass
    double creep = 0.0;         ///< axial displacement / d where the fine pass starts (elastic creep, margin_deg below slip)
    long steps = 0;
    double dt = 0.0;
    bool slipped = false;
};

/// Gravity is rotated at a constant rate until the upper rod's axial displacement exceeds
/// slip_threshold d. A coarse pass finds the slip angle roughly while saving the state every
/// save_every_deg; the fine pass restarts from the state saved margin_deg below it and tilts at
/// fine_rate, slow enough that slip run-away (time scale tau) costs < 0.1 deg.
template <int Dim>
TiltResult run_tilt(const Setup& st, const Config& cfg) {
    Solver<Dim> solver(st.scene);
    auto& B = solver.bodies();
    const double tau = std::sqrt(cfg.d / cfg.g), dt = solver.dt();
    TiltResult r;
    r.dt = dt;
    const long n_settle = std::lround(cfg.settle * tau / dt);
    for (long k = 0; k < n_settle; ++k) solver.step();
    const double x0 = B.x[0][0];
    const double threshold = cfg.slip_threshold * cfg.d;
    // Tilts from theta at `rate` [rad/tau] until slip or max_tilt; returns the slip angle or NaN.
    auto tilt = [&](double theta, double rate, std::vector<std::pair<double, std::string>>* saves) {
        const double dtheta = rate * dt / tau;
        double next_save = theta;
        while (theta < cfg.max_tilt_deg * deg) {
            if (saves && theta >= next_save) {
                saves->emplace_back(theta, solver.save_state());
                next_save += cfg.save_every_deg * deg;
            }
            theta += dtheta;
            solver.set_gravity(tilted_gravity<Dim>(cfg.tilt_constant_normal ? cfg.g / std::cos(theta) : cfg.g, theta));
            solver.step();
            ++r.steps;
            if (B.x[0][0] - x0 > threshold) return theta;
        }
        return double(NAN);
    };
    std::vector<std::pair<double, std::string>> saves;
    r.theta_coarse = tilt(0.0, cfg.coarse_rate, &saves);
    if (std::isnan(r.theta_coarse)) return r;
    // Restart below the coarse slip angle.
    std::size_t k = 0;
    for (std::size_t j = 0; j < saves.size(); ++j)
        if (saves[j].first <= r.theta_coarse - cfg.margin_deg * deg) k = j;
    solver.load_state(saves[k].second);
    r.creep = (B.x[0][0] - x0) / cfg.d;
    r.theta_c = tilt(saves[k].first, cfg.fine_rate, nullptr);
    r.slipped = !std::isnan(r.theta_c);
    return r;
}

// ---------------------------------------------------------------------------------------------
// Drag test

struct DragResult {
    double mu_eff = NAN;  ///< mean(F_t) / mean(F_n) over whole bump periods
    double mean_ft = 0.0, mean_fn = 0.0;  ///< [N] contact force on the upper rod: -axial, vertical
    double speed = 0.0;   ///< [m/s]
    long steps = 0;
};

/// The upper rod, under its weight as the fixed normal load, is pulled along +x through a stiff,
/// critically damped spring whose anchor moves at constant speed; the contact force on the rod
/// (total force minus weight minus pull) is averaged over drag_periods whole bump periods after
/// drag_lead_periods of travel.
template <int Dim>
DragResult run_drag(const Setup& st, const Config& cfg) {
    using Vec = typename Space<Dim>::Vec;
    Solver<Dim> solver(st.scene);
    auto& B = solver.bodies();
    const double tau = std::sqrt(cfg.d / cfg.g), dt = solver.dt();
    const long n_settle = std::lround(cfg.settle * tau / dt);
    for (long k = 0; k < n_settle; ++k) solver.step();
    const double period = st.s > 0.0 ? st.s : cfg.capsule_period * cfg.d;
    DragResult r;
    r.speed = cfg.drag_speed * std::sqrt(cfg.g * cfg.d) * period / cfg.d;
    const double k_s = cfg.spring * st.weight / cfg.d, c_s = 2.0 * std::sqrt(k_s * st.mass);
    const double x0 = B.x[0][0];
    const Vec g = tilted_gravity<Dim>(cfg.g, 0.0);
    const double begin = cfg.drag_lead_periods * period, end = begin + cfg.drag_periods * period;
    double sum_t = 0.0, sum_n = 0.0;
    long n = 0;
    for (long k = 0;; ++k) {
        const double travel = r.speed * (k + 1) * dt;  // anchor travel at the end of this step
        if (travel > end) break;
        // Anchor and rod positions at the force pass (after this step's drift).
        const double pull = k_s * (x0 + travel - B.x[0][0] - B.v[0][0] * dt) + c_s * (r.speed - B.v[0][0]);
        const Vec f_ext = pull * Vec::UnitX();
        solver.set_external_load(0, f_ext, Space<Dim>::zero_angvel());
        solver.step();
        ++r.steps;
        if (travel > begin) {
            const Vec contact = B.force[0] - B.mass[0] * g - f_ext;
            sum_t -= contact[0];
            sum_n += vertical<Dim>(contact);
            ++n;
        }
    }
    r.mean_ft = sum_t / n;
    r.mean_fn = sum_n / n;
    r.mu_eff = r.mean_ft / r.mean_fn;
    return r;
}

// ---------------------------------------------------------------------------------------------
// Multiple-contact stiffness

struct StiffnessResult {
    int N = 1;              ///< spheres per rod (1: capsule)
    double D0 = 0.0;        ///< axis distance at first touch [m]
    double force = 0.0;     ///< [N] normal force at the overlap
    int n_contacts = 0;     ///< active contacts the solver counts
    double k_eff = 0.0;     ///< dF/d(overlap) [N/m], central difference of solver forces
    double force_pred = 0.0;
    int n_contacts_pred = 0;
    double k_eff_pred = 0.0;
};

/// Two equal parallel rods in one plane (rod A fixed, rod B beside it, both along x) pressed to
/// axis distance D = D0 - overlap; "aligned": sphere facing sphere, D0 = d; "staggered": B shifted
/// by s/2, D0 = sqrt(d^2 - s^2/4). The force is the solver's force pass on B at rest; the prediction
/// sums the linear law over every sphere pair within d (the capsule: 2 contacts at the ends of the
/// overlap interval).
template <int Dim>
StiffnessResult run_parallel(const RodModelCase& m, bool staggered, double overlap, const Config& cfg) {
    const double d = cfg.d, s = m.s(d), L = cfg.upper_length * d;
    StiffnessResult r;
    const int N = m.capsule() ? 1 : static_cast<int>(std::lround(L / s)) + 1;
    r.N = N;
    const double shift = staggered && !m.capsule() ? 0.5 * s : 0.0;
    r.D0 = std::sqrt(d * d - shift * shift);
    const std::string model = m.capsule() ? "capsule" : m.model;
    const double L_rod = m.capsule() ? L : (N - 1) * s;
    auto measure = [&](double dlt, int& n_active) {
        std::string text = detail::header(Dim, cfg, 0.0, 0.0, cfg.steps_per_contact);
        text += detail::rod(Dim, model, d, N, s, L_rod, 0.0, 0.0, 0.0, true);
        // Rod B beside A: across (y) in 3D, up in 2D.
        if constexpr (Dim == 3)
            text += detail::rod(Dim, model, d, N, s, L_rod, shift, r.D0 - dlt, 0.0, false);
        else
            text += detail::rod(Dim, model, d, N, s, L_rod, shift, 0.0, r.D0 - dlt, false);
        Solver<Dim> solver(load_scene_from_string(text, "parallel.toml"));
        n_active = solver.n_active_contacts();
        return solver.bodies().force[1][1];
    };
    auto predict = [&](double dlt, int& n_pairs) {
        const double D = r.D0 - dlt;
        n_pairs = 0;
        if (m.capsule()) {
            n_pairs = 2;
            return 2.0 * cfg.k_n * (d - D);
        }
        double f = 0.0;
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) {
                const double dx = (j - i) * s + shift, dist = std::sqrt(dx * dx + D * D);
                if (dist < d) {
                    ++n_pairs;
                    f += cfg.k_n * (d - dist) * D / dist;
                }
            }
        return f;
    };
    const double h = 1e-3 * overlap;
    int dummy = 0;
    r.force = measure(overlap, r.n_contacts);
    r.k_eff = (measure(overlap + h, dummy) - measure(overlap - h, dummy)) / (2.0 * h);
    r.force_pred = predict(overlap, r.n_contacts_pred);
    r.k_eff_pred = (predict(overlap + h, dummy) - predict(overlap - h, dummy)) / (2.0 * h);
    return r;
}

}  // namespace rodem::friction
