// SPDX-License-Identifier: MIT
// Flat and near-flat landings: scene edits, the impact-by-impact reference of the rigid rod, and the
// measurement with the library's Solver<Dim> after the last contact.
//
// The reference works in the rod's plane of motion, (h, v) = (x, z) in 3D and (x, y) in 2D: the rod
// is a rigid body (M, I) with centre p, unit axis u and angular velocity Om (counter-clockwise in
// (h, v)); its contact features are its spheres (or capsule ends) against the plane v = 0 or against
// the fixed rod's spheres (or capsule core). Between impacts it flies freely (no gravity in the base
// scene); an impact is Newton's law at the touching feature, v_n+ = -e v_n-, as one impulse along the
// contact normal n through the sphere centre: J = -(1 + e) v_n m_eff, 1/m_eff = 1/M + (rho x n)^2 / I.
#include "harness/flat_landing.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "rodem/contact/hertz.hpp"
#include "rodem/solver.hpp"

namespace rodem::verify {
namespace {

using V2 = Eigen::Vector2d;

double cross(const V2& a, const V2& b) { return a.x() * b.y() - a.y() * b.x(); }
V2 perp(const V2& a) { return {-a.y(), a.x()}; }  // Om x a for Om = 1

/// The drop-and-bounce case that places the rod (a capsule takes alpha = 0.5's end-sphere centres
/// as its cap centres: the same tip-to-tip length and height).
DropCase drop_case(const LandCase& c) {
    DropCase d;
    d.dim = c.dim;
    d.alpha = c.model == LandModel::bumpy ? 0.0 : c.model == LandModel::superposed ? c.alpha : 0.5;
    d.damping_mass = c.damping_mass;
    d.beta_deg = c.beta_deg;
    d.k_n = c.k_n;
    d.steps_per_contact = c.steps_per_contact;
    return d;
}

/// The rigid rod's state in its plane.
struct Rigid {
    V2 p, v, u;
    double Om = 0.0;
    Rigid at(double t) const {
        const double c = std::cos(Om * t), s = std::sin(Om * t);
        return {p + t * v, v, V2(c * u.x() - s * u.y(), s * u.x() + c * u.y()), Om};
    }
    /// Velocity of the body point at q.
    V2 velocity(const V2& q) const { return v + Om * perp(q - p); }
};

/// A touching candidate: mobile point k against the wall (j = -1), against target sphere j, or
/// (capsules) mobile end k against the target core (j = -2) / target end j against the mobile
/// core (k = -2).
struct Feature {
    int k, j;
    bool operator==(const Feature&) const = default;
};
/// Gap [m] (negative: overlap), unit normal from the target to the mobile rod, and the mobile
/// point the impulse acts through.
struct Touch {
    double gap;
    V2 n, q;
};

/// The planar problem: the mobile rod's mass, inertia and shape, the target, and the law's
/// single-contact duration.
struct Landing {
    double M = 0, I = 0, e = 0;
    RodShape mob, tgt;
    bool wall = true;
    V2 c_t = V2::Zero();  ///< target rod centre (axis along +h)
    std::string law = "linear";
    LinearDashpot linear;
    Hertz hertz;

    double r() const { return mob.r(); }
    int points(const RodShape& s) const { return s.is_capsule() ? 2 : s.N; }
    double offset(const RodShape& s, int k) const {
        return s.is_capsule() ? (k == 0 ? -0.5 : 0.5) * s.L_core : s.offset(k);
    }
    double reach() const { return 0.5 * mob.L(); }
    double contact_time(double m_eff, double v_n) const {
        const double r_star = wall ? r() : 0.5 * r();
        return law == "linear" ? linear.contact_time(m_eff) : hertz.contact_time(m_eff, v_n, r_star);
    }

    Touch touch(const Rigid& s, const Feature& f) const {
        auto toward = [&](const V2& q, const V2& from) {
            const V2 d = q - from;
            const double n = d.norm();
            return Touch{n - 2.0 * r(), d / n, q};
        };
        auto closest_on = [](const V2& x, const V2& a, const V2& b) {
            const V2 ab = b - a;
            return V2(a + std::clamp((x - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) * ab);
        };
        const V2 t_dir(1.0, 0.0);
        if (f.k >= 0) {
            const V2 q = s.p + offset(mob, f.k) * s.u;
            if (f.j == -1) return {q.y() - r(), V2(0.0, 1.0), q};
            if (f.j >= 0) return toward(q, V2(c_t + offset(tgt, f.j) * t_dir));
            return toward(q, closest_on(q, V2(c_t - 0.5 * tgt.L_core * t_dir), V2(c_t + 0.5 * tgt.L_core * t_dir)));
        }
        const V2 tj = c_t + offset(tgt, f.j) * t_dir;
        return toward(closest_on(tj, V2(s.p - 0.5 * mob.L_core * s.u), V2(s.p + 0.5 * mob.L_core * s.u)), tj);
    }

    /// Calls fn(feature, touch) for every candidate that can be the closest: all mobile points on
    /// a wall; the three target spheres nearest each mobile sphere; capsule ends against cores
    /// (a target end only where its closest mobile point is inside the core, else it is the same
    /// contact as a mobile end's).
    template <class Fn>
    void features(const Rigid& s, Fn&& fn) const {
        for (int k = 0; k < points(mob); ++k) {
            if (wall) {
                fn(Feature{k, -1}, touch(s, {k, -1}));
                continue;
            }
            if (tgt.is_capsule()) {
                fn(Feature{k, -2}, touch(s, {k, -2}));
                continue;
            }
            const V2 q = s.p + offset(mob, k) * s.u;
            const int j0 = static_cast<int>(std::lround((q.x() - c_t.x()) / tgt.s + 0.5 * (tgt.N - 1)));
            for (int j = std::max(0, j0 - 1); j <= std::min(tgt.N - 1, j0 + 1); ++j) fn(Feature{k, j}, touch(s, {k, j}));
        }
        if (wall || !tgt.is_capsule()) return;
        for (int j = 0; j < 2; ++j) {
            const V2 tj = c_t + offset(tgt, j) * V2(1.0, 0.0);
            const double along = (tj - s.p).dot(s.u) / (0.5 * mob.L_core);
            if (std::abs(along) < 1.0 - 1e-9) fn(Feature{-2, j}, touch(s, {-2, j}));
        }
    }

    /// No contact can ever come: the rod is above the wall and rising, or its bounding circle is
    /// clear of the target's and receding (centre distance is convex in time).
    bool gone(const Rigid& s) const {
        const double R = reach() + r();
        if (wall) return s.p.y() - R > 0.0 && s.v.y() >= 0.0;
        const V2 d = s.p - c_t;
        return d.norm() > R + 0.5 * tgt.L() + tgt.r() && d.dot(s.v) >= 0.0;
    }
};

struct Hit {
    double t;
    Feature f;
};

/// First time after 0 at which a feature touches while approaching, in free flight from s; none
/// when the rod can never touch again. Conservative advancement: no surface point moves faster
/// than |v| + |Om| L/2, so a step of gap / that speed cannot skip a contact (floored at 1 nm of
/// travel, which only an overlap shallower than that could slip through).
std::optional<Hit> next_contact(const Landing& g, const Rigid& s0) {
    const double bound = s0.v.norm() + std::abs(s0.Om) * g.reach() + 1e-12;
    const double dt_min = 1e-9 / bound;
    double t = 0.0, t_prev = 0.0;
    for (long it = 0; it < 2000000; ++it) {
        const Rigid s = s0.at(t);
        if (g.gone(s)) return std::nullopt;
        double gmin = std::numeric_limits<double>::infinity();
        std::optional<Hit> hit;
        g.features(s, [&](const Feature& f, const Touch& k) {
            if (k.gap <= 0.0 && s.velocity(k.q).dot(k.n) < 0.0) {
                // Bisect back to where this feature's gap crosses zero; keep the earliest.
                double lo = t_prev, hi = t;
                if (g.touch(s0.at(lo), f).gap > 0.0)
                    for (int b = 0; b < 100 && hi - lo > 1e-15 * (1.0 + hi); ++b) {
                        const double mid = 0.5 * (lo + hi);
                        (g.touch(s0.at(mid), f).gap > 0.0 ? lo : hi) = mid;
                    }
                if (!hit || hi < hit->t) hit = Hit{hi, f};
            } else if (k.gap > 0.0) {
                gmin = std::min(gmin, k.gap);
            }
        });
        if (hit) return hit;
        t_prev = t;
        t += std::max(std::isfinite(gmin) ? gmin / bound : dt_min, dt_min);
    }
    throw std::runtime_error("flat landing reference: free flight did not resolve");
}

/// Whether a feature other than f comes into contact within `horizon` of free flight from s (the
/// impact at f would then not be a point impact).
bool crowded(const Landing& g, const Rigid& s, const Feature& f, double horizon) {
    bool other = false;
    for (int k = 1; k <= 8 && !other; ++k)
        g.features(s.at(horizon * k / 8.0),
                   [&](const Feature& h, const Touch& t) { other = other || (!(h == f) && t.gap <= 0.0); });
    return other;
}

template <int Dim>
Landing landing_of(const Solver<Dim>& solver, const Scene& scene) {
    const auto& B = solver.bodies();
    const int b = B.mobile.at(0), up = Dim - 1;
    Landing g;
    g.M = B.mass[b];
    if constexpr (Dim == 3)
        g.I = B.inertia[b][0];
    else
        g.I = B.inertia[b];
    g.mob = B.shape[b];
    g.wall = !solver.walls().empty();
    for (int o = 0; o < B.n_bodies(); ++o)
        if (B.fixed[o]) g.tgt = B.shape[o], g.c_t = V2(B.x[o][0], B.x[o][up]);
    const MaterialSpec& m = scene.materials.front();
    g.e = m.restitution;
    g.law = m.contact;
    g.linear = LinearDashpot::from_restitution(m.stiffness, m.restitution);
    if (m.contact == "hertz")
        g.hertz = Hertz::from_restitution(m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio)),
                                          m.restitution);
    return g;
}

template <int Dim>
Rigid rigid_of(const Solver<Dim>& solver) {
    const auto& B = solver.bodies();
    const int b = B.mobile.at(0), up = Dim - 1;
    Rigid s;
    s.p = V2(B.x[b][0], B.x[b][up]);
    s.v = V2(B.v[b][0], B.v[b][up]);
    s.u = V2(B.a[b][0], B.a[b][up]);
    // Counter-clockwise in (x, z) is -omega_y; in (x, y) it is omega_z.
    if constexpr (Dim == 3)
        s.Om = -B.w[b].y();
    else
        s.Om = B.w[b];
    return s;
}

/// Rebound in the drop-and-bounce sense: vertical V, and w > 0 lifting the end at -x.
Rebound rebound_of(const Rigid& s) { return {s.v.y(), -s.Om}; }

template <int Dim>
LandReference reference_dim(const LandCase& c) {
    const Scene scene = make_land_scene(c);
    const Solver<Dim> solver(scene);
    const Landing g = landing_of(solver, scene);
    Rigid s = rigid_of(solver);
    LandReference ref;
    double t = 0.0;
    bool crowd = false;
    while (auto hit = next_contact(g, s)) {
        if (ref.impacts.size() == 100) throw std::runtime_error("flat landing reference: more than 100 impacts");
        s = s.at(hit->t);
        t += hit->t;
        const Touch k = g.touch(s, hit->f);
        const double lever = cross(k.q - s.p, k.n);
        const double v_n = s.velocity(k.q).dot(k.n);
        const double m_eff = 1.0 / (1.0 / g.M + lever * lever / g.I);
        LandImpact imp{t, -v_n, m_eff, g.contact_time(m_eff, -v_n), false};
        // Free flight for t_c / pi reaches the impact's deepest overlap (undamped linear: v_n / omega_0;
        // Hertz: t_c = 2.94 delta_max / v_n).
        imp.crowded = crowded(g, s, hit->f, imp.t_c / std::numbers::pi);
        crowd = crowd || imp.crowded;
        const double J = -(1.0 + g.e) * v_n * m_eff;
        s.v += (J / g.M) * k.n;
        s.Om += J * lever / g.I;
        ref.impacts.push_back(imp);
    }
    ref.min_gap_over_tc = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < ref.impacts.size(); ++i) {
        const auto &a = ref.impacts[i - 1], &b = ref.impacts[i];
        ref.min_gap_over_tc = std::min(ref.min_gap_over_tc, (b.t - a.t) / std::max(a.t_c, b.t_c));
    }
    ref.crowded = crowd;
    const bool separate = ref.min_gap_over_tc > 2.0;
    ref.regime = separate ? "separate" : "overlapping";
    const double nan = std::numeric_limits<double>::quiet_NaN();
    ref.rebound = separate ? rebound_of(s) : Rebound{nan, nan};
    return ref;
}

template <int Dim>
LandResult simulate_dim(const LandCase& c) {
    const Scene scene = make_land_scene(c);
    const auto t0 = std::chrono::steady_clock::now();
    Solver<Dim> solver(scene);
    const Landing g = landing_of(solver, scene);
    LandResult r;
    r.dt = solver.dt();
    r.t_c_min = solver.contact_time_min();
    r.t_c_single = solver.contact_time_single();
    // Free flight is checked for a further contact once none has pushed for one compound contact
    // time; before the first touch and until then, the solver just steps.
    const double quiet = solver.contact_time_min(), t_cap = 0.02;
    bool touched = false, in_contact = false;
    double last = 0.0, next_check = 0.0;
    while (true) {
        if (solver.time() > t_cap) throw std::runtime_error("flat landing: still in contact at the time cap");
        solver.step();
        const int n = solver.n_active_contacts();
        if (n > 0) {
            r.impacts += !in_contact;
            in_contact = touched = true;
            last = solver.time();
            r.max_active = std::max(r.max_active, n);
            continue;
        }
        in_contact = false;
        if (!touched || solver.time() - last < quiet || solver.time() < next_check) continue;
        const auto hit = next_contact(g, rigid_of(solver));
        if (!hit) break;
        next_check = solver.time() + hit->t;
    }
    r.rebound = rebound_of(rigid_of(solver));
    r.steps = solver.steps();
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace

const char* land_model_name(LandModel m) {
    switch (m) {
        case LandModel::bumpy: return "bumpy";
        case LandModel::superposed: return "superposed";
        case LandModel::spherocylinder: return "spherocylinder";
    }
    return "?";
}
const char* land_target_name(LandTarget t) { return t == LandTarget::wall ? "wall" : "rod"; }
const char* law_name(const std::string& k) { return k.c_str(); }

Scene make_land_scene(const LandCase& c) {
    const DropCase d = drop_case(c);
    Scene s = make_scene(d);
    RodSpec& rod = s.rods.at(0);
    if (c.model == LandModel::spherocylinder) {
        rod.model = RodModel::spherocylinder;
        rod.length = geometry(d).total_length - rod.diameter;
        rod.spheres = 1;
        rod.spacing = 0.0;
    }
    if (c.restitution > 0.0)
        for (auto& m : s.materials) m.restitution = c.restitution;
    if (c.law == "hertz")
        for (auto& m : s.materials) {
            m.contact = "hertz";
            m.stiffness = 0.0;
            m.youngs_modulus = c.youngs_modulus;
            m.poisson_ratio = land_poisson_ratio;
        }
    if (c.target == LandTarget::rod) {
        // Same rod, lying along x with its top at the wall's height: the mobile rod's lowest
        // point keeps the base scene's gap above it, and at beta = 90 deg the spheres align.
        RodSpec fixed = rod;
        fixed.fixed = true;
        fixed.velocity = {0.0, 0.0, 0.0};
        fixed.angular_velocity = {0.0, 0.0, 0.0};
        fixed.axis = {1.0, 0.0, 0.0};
        fixed.position = {0.0, 0.0, 0.0};
        fixed.position[c.dim - 1] = -0.5 * rod.diameter;
        s.rods.push_back(fixed);
        s.walls.clear();
    }
    return s;
}

LandScale land_scale(const LandCase& c) {
    const DropGeometry g = geometry(drop_case(c));
    return {g.v_in, c.restitution > 0.0 ? c.restitution : g.e, g.shape.L()};
}

LandReference land_reference(const LandCase& c) {
    if (c.beta_deg == 90.0) {
        const LandScale sc = land_scale(c);
        LandReference ref;
        ref.rebound = {sc.e * sc.v_in, 0.0};
        ref.regime = "flat";
        ref.min_gap_over_tc = 0.0;
        return ref;
    }
    return c.dim == 3 ? reference_dim<3>(c) : reference_dim<2>(c);
}

LandResult simulate_landing(const LandCase& c) { return c.dim == 3 ? simulate_dim<3>(c) : simulate_dim<2>(c); }

}  // namespace rodem::verify
