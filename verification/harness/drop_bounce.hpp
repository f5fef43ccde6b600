// SPDX-License-Identifier: MIT
// Drop-and-bounce case (docs/verification.md): scene set-up from data/drop_bounce_*.toml, the rigid-body
// impulse theory (paper Eq. 2/3), a tight-tolerance GSL odeiv2 solution of the same contact, and
// the measurement of V+ and omega+ with the library's Solver<Dim> right after the first contact.
#pragma once
#include <string>

#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/mass_properties.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem::verify {

/// What the automatic time step divides: the single end contact's duration (the paper's
/// convention, the default here) or the solver's own choice, which also counts compound contacts.
enum class DtBasis { single, solver };

/// One drop-and-bounce configuration. Everything not listed comes from the base scene file
/// (d, density, e, mu = 0, V-, wall, 2D thickness).
struct DropCase {
    int dim = 3;
    double alpha = 0.5;  ///< overlap ratio 1 - s/d; 0 is the bumpy rod (model = "bumpy")
    DampingMassKind damping_mass = DampingMassKind::contact;
    double beta_deg = 45.0;          ///< rod axis from the vertical [deg]
    double k_n = 2.0e5;              ///< normal stiffness [N/m]
    double steps_per_contact = 50;   ///< automatic dt = t_c(m_min) / steps_per_contact
    DtBasis dt_basis = DtBasis::single;
    /// Keep stepping to the scene's duration after the rebound is recorded, as `rodem run` would
    /// (the run-time study: the cost of a fixed physical time, which grows with sqrt(k_n)).
    bool full_duration = false;
};

/// Rod and material of a case, resolved from the base scene at fixed tip-to-tip length L + d.
struct DropGeometry {
    RodShape shape;          ///< N, d, s
    double total_length;     ///< L + d [m], kept from the base scene
    double rho;              ///< density [kg/m^3]
    double thickness;        ///< 2D disk thickness [m] (unused in 3D)
    double e;                ///< restitution
    double v_in;             ///< V- > 0, approach speed of the centre of mass [m/s]
    MassProperties mass;     ///< from the library's mass_properties (same model as the scene)
};

/// Post-impact state: V (centre-of-mass vertical velocity, up positive) [m/s] and omega
/// [rad/s], positive when it lifts the lower end (the sense Eq. 2 predicts).
struct Rebound {
    double V = 0.0;
    double w = 0.0;
};

/// What a simulated bounce returns beyond the rebound.
struct SimResult {
    Rebound rebound;
    double dt = 0.0;             ///< [s]
    double t_c_min = 0.0;        ///< solver's shortest contact time (what dt divides) [s]
    long steps = 0;              ///< steps run in total (approach + contact)
    long contact_steps = 0;      ///< steps with at least one active contact
    int max_active = 0;          ///< most sphere-wall contacts active at once
    double wall_s = 0.0;         ///< wall time of construction + stepping [s]
};

/// The base scene of a dimension (data/drop_bounce_{2,3}d.toml under data_dir), loaded once.
const Scene& base_scene(int dim);
/// Where the base scenes are read from; default RODEM_SOURCE_DIR/data.
void set_data_dir(const std::string& dir);

DropGeometry geometry(const DropCase& c);
/// The base scene edited field by field for this case: rod geometry and model, axis at beta,
/// lowest sphere a gap above the wall, stiffness, damping mass, steps per contact.
Scene make_scene(const DropCase& c);

/// Paper Eq. 2/3: omega+ = M a (1+e) V- / (I_perp + M a^2), V+ = e V- - a omega+, a = (L/2) sin beta.
Rebound theory(const DropCase& c);
/// Tight-tolerance GSL odeiv2 (rk8pd) solution of the same clipped spring-dashpot contact on the
/// lowest sphere of the rigid rod, moving in its plane (z, theta), integrated from first touch to
/// the end of contact (force back to zero), located by bisection.
Rebound reference_ode(const DropCase& c);
/// Runs the library's Solver on make_scene(c) until the first contact has ended.
SimResult simulate(const DropCase& c);

/// Errors as docs/verification.md defines them.
struct Errors {
    double V_scaled;  ///< |V_sim - V_th| / V-
    double w_rel;     ///< |w_sim - w_th| / |w_th|, NaN where w_th = 0 (beta = 0)
    double w_scaled;  ///< |w_sim - w_th| / (2 V- / L)
};
Errors errors(const DropCase& c, const Rebound& sim, const Rebound& ref);

const char* model_name(double alpha);
const char* damping_name(DampingMassKind k);

}  // namespace rodem::verify
