// SPDX-License-Identifier: MIT
// Flat and near-flat landings: a rod of the drop-and-bounce base scene lands at beta = 80 ... 90 deg
// on the wall or on a fixed parallel rod of the same model, where several sphere contacts touch at
// once and the end impacts come close in time. The references: at beta = 90 deg, V+ = e V- and no
// spin; below, Newton's restitution applied impact by impact to the rigid rod (free flight between
// impacts, each impact a point impulse along its contact normal).
#pragma once
#include <string>
#include <vector>

#include "harness/drop_bounce.hpp"

namespace rodem::verify {

enum class LandModel { bumpy, superposed, spherocylinder };
enum class LandTarget { wall, rod };

/// One landing. Everything not listed comes from the base scene (d, tip-to-tip length, density,
/// e, V-, gap, no gravity); dt is the solver's automatic one (compound contacts counted).
struct LandCase {
    int dim = 3;
    LandModel model = LandModel::superposed;
    double alpha = 0.5;  ///< superposed only (bumpy: 0; spherocylinder: unused)
    LandTarget target = LandTarget::wall;
    DampingMassKind damping_mass = DampingMassKind::contact;
    std::string law = "linear";
    double beta_deg = 90.0;
    double steps_per_contact = 50;
    /// The study's linear stiffness (the paper's) and Hertz modulus: E = 1e8 Pa gives a flat
    /// landing's contact time within a factor 2 of the linear one's.
    double k_n = 2.0e5;             ///< [N/m]
    double youngs_modulus = 1.0e8;  ///< [Pa], Poisson ratio land_poisson_ratio
    double restitution = 0.0;       ///< e; 0 = the base scene's
};
constexpr double land_poisson_ratio = 0.3;

/// The base scene edited for the case: model, law, damping mass; the target is the wall, or a
/// fixed rod along x whose top is the gap below the mobile rod's lowest point (no wall).
Scene make_land_scene(const LandCase& c);

/// One point impact of the impact-by-impact reference.
struct LandImpact {
    double t;        ///< time of first touch [s] from the start
    double v_n;      ///< approach speed of the contact point along the normal (> 0) [m/s]
    double m_eff;    ///< effective mass at the contact along the normal [kg]
    double t_c;      ///< that contact's duration alone [s]
    bool crowded;    ///< another sphere contact starts within the impact's deepest overlap
};

struct LandReference {
    Rebound rebound;                   ///< NaN where no closed form (overlapping)
    std::vector<LandImpact> impacts;   ///< empty for beta = 90 deg
    /// "flat" (beta = 90: e V-, no spin), "separate" (impacts apart by more than 2 contact times)
    /// or "overlapping".
    std::string regime;
    /// Some impact is not a one-sphere contact: another sphere (or target sphere) comes within
    /// its deepest overlap.
    bool crowded = false;
    double min_gap_over_tc = 0.0;      ///< smallest time between impacts / the longer contact time
};
LandReference land_reference(const LandCase& c);

struct LandResult {
    Rebound rebound;      ///< after the last contact (V vertical, w > 0 lifts the lower end)
    double dt = 0.0;      ///< [s]
    double t_c_min = 0.0, t_c_single = 0.0;  ///< the solver's contact times [s]
    long steps = 0;
    int max_active = 0;   ///< most sphere contacts pushing at once
    int impacts = 0;      ///< separate contact phases seen
    double wall_s = 0.0;
};
/// Runs the landing until no contact is left and free flight can never bring one (or a cap).
LandResult simulate_landing(const LandCase& c);

const char* land_model_name(LandModel m);
const char* land_target_name(LandTarget t);
const char* law_name(const std::string& k);
/// V- [m/s], restitution and the rod's L (end sphere centres or cap centres) [m] of a case.
struct LandScale {
    double v_in, e, L;
};
LandScale land_scale(const LandCase& c);

/// What the headline reports of the study.
struct FlatLandingSummary {
    /// Worst flat landing (beta = 90, contact damping mass) per law: |V+ - e V-| / (e V-) and
    /// spurious spin |w| (L/2) / V-, with where they occur.
    double flat_V_linear = 0, flat_V_hertz = 0, flat_spin = 0;
    std::string where_V_linear, where_V_hertz, where_spin;
    /// End impacts separate in time (contact damping mass): worst |V - V_ref| / V- and
    /// |w - w_ref| (L/2) / V-, over point impacts (one sphere contact each) and over crowded ones.
    double sep_V = 0, sep_w = 0, crowd_V = 0, crowd_w = 0;
    std::string where_sep_V, where_sep_w, where_crowd_V, where_crowd_w;
    int n_separate = 0, n_crowded = 0, n_overlapping = 0, runs = 0;
    /// The crowded cases again at higher stiffness: worst V and w errors per k_n; and with e = 1
    /// at the study's k_n (no damping at all).
    std::vector<double> stiff_k, stiff_V, stiff_w;
    double elastic_V = 0, elastic_w = 0;
    /// Hertz flat landings at other moduli: worst |V+ - e V-| / (e V-) per E.
    std::vector<double> hertz_E, hertz_V;
    /// Flat on a wall, 3D superposed alpha = 0.5: V+ / (e V-) per damping mass.
    double paper_rod_contact = 0, paper_rod_isolated = 0, paper_rod_body = 0;
    double wall_s = 0;
};

/// The study: every case into OUT/flat_landing.csv, the restitution table
/// OUT/flat_landing_restitution.{md,csv}, the stiffness check of the crowded end impacts
/// (flat_landing_stiffness.csv) and the Hertz modulus scan (flat_landing_hertz_modulus.csv);
/// fills the summary.
void study_flat_landing(const std::string& out, FlatLandingSummary& summary);
/// Headline rows (target | measured | met) of the summary.
std::string flat_landing_headline(const FlatLandingSummary& s);

}  // namespace rodem::verify
