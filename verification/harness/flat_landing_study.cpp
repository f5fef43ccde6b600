// SPDX-License-Identifier: MIT
// The flat-landing study: beta = 80 ... 90 deg for every model, both dimensions and both targets,
// the damping masses and Hertz at 90 deg; the tables and the headline rows.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "harness/flat_landing.hpp"
#include "harness/table.hpp"

namespace rodem::verify {
namespace {

struct Run {
    LandCase c;
    LandReference ref;
    LandResult sim;
    double V_err;      ///< |V - V_ref| / V-
    double V_err_rel;  ///< |V - V_ref| / |V_ref|
    double w_err;      ///< |w - w_ref| (L/2) / V- (at 90 deg: the spurious spin)
};

Run run(const LandCase& c) {
    Run r{c, land_reference(c), simulate_landing(c), 0, 0, 0};
    const LandScale sc = land_scale(c);
    r.V_err = std::abs(r.sim.rebound.V - r.ref.rebound.V) / sc.v_in;
    r.V_err_rel = std::abs(r.sim.rebound.V - r.ref.rebound.V) / std::abs(r.ref.rebound.V);
    r.w_err = std::abs(r.sim.rebound.w - r.ref.rebound.w) * 0.5 * sc.L / sc.v_in;
    return r;
}

std::string where(const LandCase& c) {
    const std::string a = c.model == LandModel::superposed ? fmt::format(" {:g}", c.alpha) : "";
    return fmt::format("{}D {}{} on a {}, beta = {:g}°", c.dim, land_model_name(c.model), a, land_target_name(c.target),
                       c.beta_deg);
}

int n_spheres(const LandCase& c) {
    if (c.model == LandModel::spherocylinder) return 1;
    const Scene s = make_land_scene(c);
    return s.rods.front().spheres;
}

const std::vector<std::string> run_columns = {
    "dim",    "model",  "alpha",    "N",         "target",    "damping_mass", "law",    "beta_deg",
    "V_sim",  "w_sim",  "V_ref",    "w_ref",     "V_err",     "V_err_rel",    "w_err",  "n_touching",
    "impacts_sim", "impacts_ref", "regime", "crowded", "min_gap_over_tc", "dt", "t_c_min", "steps", "wall_s"};

void add_run(Table& t, const Run& r) {
    const LandCase& c = r.c;
    t.row()
        .add(c.dim)
        .add(land_model_name(c.model))
        .add(c.model == LandModel::spherocylinder ? std::numeric_limits<double>::quiet_NaN() : c.alpha)
        .add(n_spheres(c))
        .add(land_target_name(c.target))
        .add(damping_name(c.damping_mass))
        .add(law_name(c.law))
        .add(c.beta_deg)
        .add(r.sim.rebound.V)
        .add(r.sim.rebound.w)
        .add(r.ref.rebound.V)
        .add(r.ref.rebound.w)
        .add(r.V_err)
        .add(r.V_err_rel)
        .add(r.w_err)
        .add(r.sim.max_active)
        .add(r.sim.impacts)
        .add(static_cast<int>(r.ref.impacts.size()))
        .add(r.ref.regime)
        .add(r.ref.crowded ? 1 : 0)
        .add(r.ref.min_gap_over_tc)
        .add(r.sim.dt)
        .add(r.sim.t_c_min)
        .add(r.sim.steps)
        .add(r.sim.wall_s);
}

/// Keeps the worst value and where it occurred.
void worst(double x, const LandCase& c, double& best, std::string& at) {
    if (x > best || at.empty()) best = std::max(best, x), at = where(c);
}

void summarise(const Run& r, FlatLandingSummary& s) {
    const LandCase& c = r.c;
    ++s.runs;
    if (c.damping_mass != DampingMassKind::contact) return;
    if (r.ref.regime == "flat") {
        if (c.law == "linear")
            worst(r.V_err_rel, c, s.flat_V_linear, s.where_V_linear);
        else
            worst(r.V_err_rel, c, s.flat_V_hertz, s.where_V_hertz);
        worst(r.w_err, c, s.flat_spin, s.where_spin);
    } else if (r.ref.regime == "separate" && !r.ref.crowded) {
        ++s.n_separate;
        worst(r.V_err, c, s.sep_V, s.where_sep_V);
        worst(r.w_err, c, s.sep_w, s.where_sep_w);
    } else if (r.ref.regime == "separate") {
        ++s.n_crowded;
        worst(r.V_err, c, s.crowd_V, s.where_crowd_V);
        worst(r.w_err, c, s.crowd_w, s.where_crowd_w);
    } else {
        ++s.n_overlapping;
    }
}

std::string pct(double x, int digits = 3) { return fmt::format("{:.{}f} %", 100.0 * x, digits); }

struct ModelChoice {
    LandModel model;
    double alpha;
};

/// The 90-deg rows of one (dim, model, target): V+ / V- per law and damping mass.
void restitution_rows(const std::vector<Run>& runs, Table& csv, Table& md) {
    for (const char* law : {"linear", "hertz"}) {
        std::vector<std::string> cells;
        int touching = 0;
        const Run* any = nullptr;
        for (DampingMassKind dm : {DampingMassKind::contact, DampingMassKind::isolated, DampingMassKind::body})
            for (const Run& r : runs)
                if (r.c.beta_deg == 90.0 && r.c.law == law && r.c.damping_mass == dm) {
                    const LandScale sc = land_scale(r.c);
                    csv.row()
                        .add(r.c.dim)
                        .add(land_model_name(r.c.model))
                        .add(r.c.model == LandModel::spherocylinder ? std::numeric_limits<double>::quiet_NaN() : r.c.alpha)
                        .add(land_target_name(r.c.target))
                        .add(law_name(law))
                        .add(damping_name(dm))
                        .add(r.sim.max_active)
                        .add(r.sim.rebound.V / sc.v_in)
                        .add(r.sim.rebound.V / (sc.e * sc.v_in))
                        .add(r.w_err);
                    cells.push_back(fmt::format("{:.4f}", r.sim.rebound.V / sc.v_in));
                    touching = std::max(touching, r.sim.max_active);
                    any = &r;
                }
        if (!any) continue;
        const LandCase& c = any->c;
        const std::string a = c.model == LandModel::superposed ? fmt::format("{:g}", c.alpha)
                              : c.model == LandModel::bumpy    ? "0"
                                                               : "";
        md.row().add(c.dim).add(land_model_name(c.model)).add(a).add(land_target_name(c.target)).add(law_name(law))
            .add(touching);
        for (const auto& x : cells) md.add(x);
    }
}

/// Every run of one dimension, model and target: the beta sweep (contact damping mass, linear),
/// then at 90 deg the other damping masses and Hertz with all three.
std::vector<Run> group_runs(int dim, const ModelChoice& m, LandTarget target) {
    LandCase c;
    c.dim = dim, c.model = m.model, c.alpha = m.alpha, c.target = target;
    std::vector<Run> runs;
    for (double beta : {80.0, 84.0, 86.0, 88.0, 89.0, 89.9, 90.0}) {
        c.beta_deg = beta;
        runs.push_back(run(c));
    }
    c.beta_deg = 90.0;
    for (DampingMassKind dm : {DampingMassKind::isolated, DampingMassKind::body}) {
        c.damping_mass = dm;
        runs.push_back(run(c));
    }
    c.law = "hertz";
    for (DampingMassKind dm : {DampingMassKind::contact, DampingMassKind::isolated, DampingMassKind::body}) {
        c.damping_mass = dm;
        runs.push_back(run(c));
    }
    return runs;
}

const std::vector<ModelChoice> land_models = {{LandModel::bumpy, 0.0},
                                              {LandModel::superposed, 0.5},
                                              {LandModel::superposed, 0.9},
                                              {LandModel::spherocylinder, 0.0}};

/// The crowded end impacts (several spheres of one end touching) again at higher stiffness, and
/// with e = 1: their departure from the point-impact reference is a finite-stiffness effect if it
/// falls with k_n, and not the damping's if it stays without any.
void stiffness_check(const std::string& out, FlatLandingSummary& s) {
    Table t({"dim", "model", "alpha", "target", "beta_deg", "k_n", "e", "V_sim", "V_ref", "w_sim", "w_ref", "V_err",
             "w_err", "n_touching", "crowded", "regime", "steps"});
    const std::vector<double> ks = {2e5, 2e6, 2e7};
    s.stiff_k = ks, s.stiff_V.assign(ks.size(), 0.0), s.stiff_w.assign(ks.size(), 0.0);
    for (int dim : {3, 2})
        for (const ModelChoice& m : {land_models[0], land_models[1], land_models[2]})
            for (LandTarget target : {LandTarget::wall, LandTarget::rod})
                for (std::size_t i = 0; i <= ks.size(); ++i) {
                    LandCase c;
                    c.dim = dim, c.model = m.model, c.alpha = m.alpha, c.target = target, c.beta_deg = 89.0;
                    const bool elastic = i == ks.size();
                    c.k_n = elastic ? ks[0] : ks[i];
                    if (elastic) c.restitution = 1.0;
                    const Run r = run(c);
                    ++s.runs;
                    t.row().add(dim).add(land_model_name(m.model)).add(m.alpha).add(land_target_name(target))
                        .add(c.beta_deg).add(c.k_n).add(land_scale(c).e).add(r.sim.rebound.V).add(r.ref.rebound.V)
                        .add(r.sim.rebound.w).add(r.ref.rebound.w).add(r.V_err).add(r.w_err).add(r.sim.max_active)
                        .add(r.ref.crowded ? 1 : 0).add(r.ref.regime).add(r.sim.steps);
                    if (elastic) {
                        s.elastic_V = std::max(s.elastic_V, r.V_err), s.elastic_w = std::max(s.elastic_w, r.w_err);
                    } else {
                        s.stiff_V[i] = std::max(s.stiff_V[i], r.V_err), s.stiff_w[i] = std::max(s.stiff_w[i], r.w_err);
                    }
                }
    t.write_csv(out + "/flat_landing_stiffness.csv");
}

/// Hertz flat landings at other moduli: how far the neighbouring sphere pairs of aligned rods
/// engage (their overlap trails the aligned pairs' by about s^2 / (2 d)) sets the compound's error.
void hertz_modulus_scan(const std::string& out, FlatLandingSummary& s) {
    Table t({"dim", "model", "alpha", "target", "youngs_modulus", "n_touching", "V_over_eVin"});
    s.hertz_E = {1e8, 3e8, 1e9, 1e10}, s.hertz_V.assign(s.hertz_E.size(), 0.0);
    for (int dim : {3, 2})
        for (const ModelChoice& m : land_models)
            for (LandTarget target : {LandTarget::wall, LandTarget::rod})
                for (std::size_t i = 0; i < s.hertz_E.size(); ++i) {
                    LandCase c;
                    c.dim = dim, c.model = m.model, c.alpha = m.alpha, c.target = target;
                    c.law = "hertz", c.youngs_modulus = s.hertz_E[i];
                    const Run r = run(c);
                    const LandScale sc = land_scale(c);
                    t.row().add(dim).add(land_model_name(m.model)).add(m.alpha).add(land_target_name(target))
                        .add(c.youngs_modulus).add(r.sim.max_active).add(r.sim.rebound.V / (sc.e * sc.v_in));
                    ++s.runs;
                    s.hertz_V[i] = std::max(s.hertz_V[i], r.V_err_rel);
                }
    t.write_csv(out + "/flat_landing_hertz_modulus.csv");
}

}  // namespace

void study_flat_landing(const std::string& out, FlatLandingSummary& s) {
    const auto t0 = std::chrono::steady_clock::now();
    s = FlatLandingSummary{};
    Table all(run_columns);
    Table rest({"dim", "model", "alpha", "target", "law", "damping_mass", "n_touching", "V_over_Vin", "V_over_eVin",
                "spin_scaled"});
    Table rest_md({"dim", "model", "alpha", "target", "law", "sphere contacts at once", "V+/V- contact",
                   "V+/V- isolated", "V+/V- body"});
    fmt::print("\n== flat and near-flat landings: beta = 80..90 deg, k_n = 2e5 N/m (Hertz: E = {:g} Pa), solver's "
               "automatic dt (50 steps per contact) ==\n",
               LandCase{}.youngs_modulus);
    fmt::print("{:>3} {:>14} {:>5} {:>6} {:>18} {:>18} {:>16}\n", "dim", "model", "alpha", "target", "flat V+/(eV-) lin",
               "flat V+/(eV-) hz", "max V err sep.");
    for (int dim : {3, 2})
        for (const ModelChoice& m : land_models)
            for (LandTarget target : {LandTarget::wall, LandTarget::rod}) {
                const std::vector<Run> runs = group_runs(dim, m, target);
                double flat_lin = 0, flat_h = 0, sep = 0;
                for (const Run& r : runs) {
                    add_run(all, r);
                    summarise(r, s);
                    if (r.c.damping_mass != DampingMassKind::contact) continue;
                    const LandScale sc = land_scale(r.c);
                    const double x = r.sim.rebound.V / (sc.e * sc.v_in);
                    if (r.ref.regime == "flat") (r.c.law == "linear" ? flat_lin : flat_h) = x;
                    if (r.ref.regime == "separate") sep = std::max(sep, r.V_err);
                }
                restitution_rows(runs, rest, rest_md);
                if (dim == 3 && m.model == LandModel::superposed && m.alpha == 0.5 && target == LandTarget::wall)
                    for (const Run& r : runs)
                        if (r.c.beta_deg == 90.0 && r.c.law == "linear") {
                            const LandScale sc = land_scale(r.c);
                            const double x = r.sim.rebound.V / (sc.e * sc.v_in);
                            (r.c.damping_mass == DampingMassKind::contact    ? s.paper_rod_contact
                             : r.c.damping_mass == DampingMassKind::isolated ? s.paper_rod_isolated
                                                                             : s.paper_rod_body) = x;
                        }
                fmt::print("{:>3} {:>14} {:>5.2g} {:>6} {:>18.5f} {:>18.5f} {:>16}\n", dim, land_model_name(m.model),
                           m.alpha, land_target_name(target), flat_lin, flat_h, pct(sep));
            }
    all.write_csv(out + "/flat_landing.csv");
    rest.write_csv(out + "/flat_landing_restitution.csv");
    rest_md.write_md(out + "/flat_landing_restitution.md",
                     "Flat landing (beta = 90 deg, V- = 2 m/s, e = 0.8): effective restitution V+/V- against the "
                     "number of sphere contacts touching at once, per damping mass (linear k_n = 2e5 N/m; Hertz E = "
                     "1e8 Pa, nu = 0.3; solver's automatic dt, 50 steps per contact)");
    stiffness_check(out, s);
    hertz_modulus_scan(out, s);
    s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("flat landings: {} runs in {:.1f} s; near-flat runs: {} separate point impacts, {} separate in time with "
               "crowded ends, {} overlapping\n",
               s.runs, s.wall_s, s.n_separate, s.n_crowded, s.n_overlapping);
}

std::string flat_landing_headline(const FlatLandingSummary& s) {
    auto status = [](bool ok) { return ok ? "met" : "**missed**"; };
    auto list = [](const std::vector<double>& keys, const std::vector<double>& v, const char* unit) {
        std::string o;
        for (std::size_t i = 0; i < v.size(); ++i)
            o += fmt::format("{}{:g} {}: {}", i ? ", " : "", keys[i], unit, pct(v[i]));
        return o;
    };
    std::string t;
    t += "\n| flat and near-flat landings (bumpy, superposed 0.5 / 0.9, spherocylinder; 2D and 3D; on the wall and on a "
         "fixed parallel rod; contact damping mass, solver's automatic dt) | target | measured | |\n|---|---|---|---|\n";
    t += fmt::format("| flat (beta = 90°), linear: worst \\|V+ - e V-\\| / (e V-) | <= 0.5 % | {} ({}) | {} |\n",
                     pct(s.flat_V_linear), s.where_V_linear, status(s.flat_V_linear <= 5e-3));
    t += fmt::format("| flat (beta = 90°), Hertz (E = 1e8 Pa): worst \\|V+ - e V-\\| / (e V-) | <= 1 % | {} ({}) | {} |\n",
                     pct(s.flat_V_hertz), s.where_V_hertz, status(s.flat_V_hertz <= 1e-2));
    t += fmt::format("| the same, Hertz at other moduli (worst over models, dims, targets) | | {} | |\n",
                     list(s.hertz_E, s.hertz_V, "Pa"));
    t += fmt::format("| flat (beta = 90°), both laws: worst spurious spin \\|omega+\\| (L/2) / V- | < 0.5 % | {} ({}) "
                     "| {} |\n",
                     pct(s.flat_spin, 4), s.where_spin, status(s.flat_spin < 5e-3));
    t += fmt::format("| separate end impacts, one sphere contact each ({} runs): worst \\|V+ - V_ref\\| / V- / "
                     "\\|omega+ - omega_ref\\| (L/2) / V- vs impact by impact | <= 1 % | {} ({}) / {} ({}) | {} |\n",
                     s.n_separate, pct(s.sep_V), s.where_sep_V, pct(s.sep_w), s.where_sep_w,
                     status(s.sep_V <= 1e-2 && s.sep_w <= 1e-2));
    t += fmt::format("| separate in time but crowded: several spheres of one end touch ({} runs), the same errors "
                     "| <= 1 % | "
                     "{} ({}) / {} ({}) | {} |\n",
                     s.n_crowded, pct(s.crowd_V), s.where_crowd_V, pct(s.crowd_w), s.where_crowd_w,
                     status(s.crowd_V <= 1e-2 && s.crowd_w <= 1e-2));
    t += fmt::format("| the crowded beta = 89° cases at higher k_n (worst V / omega error) | | {} / {} | |\n",
                     list(s.stiff_k, s.stiff_V, "N/m"), list(s.stiff_k, s.stiff_w, "N/m"));
    t += fmt::format("| the same cases with e = 1 (no damping), k_n = 2e5 N/m | | {} / {} | |\n", pct(s.elastic_V),
                     pct(s.elastic_w));
    t += fmt::format("| overlapping impacts (no closed form; plotted) | | {} runs | |\n", s.n_overlapping);
    t += fmt::format("| paper's rod (3D, N = 21, alpha = 0.5) flat on the wall: V+ / (e V-) with contact / isolated / "
                     "body damping mass | | {:.4f} / {:.4f} / {:.4f} | |\n",
                     s.paper_rod_contact, s.paper_rod_isolated, s.paper_rod_body);
    t += fmt::format("| flat-landing study wall time ({} runs) | < 60 s | {:.1f} s | {} |\n", s.runs, s.wall_s,
                     status(s.wall_s < 60.0));
    return t;
}

}  // namespace rodem::verify
