// SPDX-License-Identifier: MIT
// Solver<Dim>: owns the state of a scene and advances it (SPEC §2-3). The one engine used by the
// command line, the verification harness and the benchmarks.
#pragma once
#include <variant>
#include <vector>

#include "rodem/bodies.hpp"
#include "rodem/contact/hertz.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/contact/tangential.hpp"
#include "rodem/mass_properties.hpp"
#include "rodem/neighbor/neighbor_list.hpp"
#include "rodem/scene.hpp"
#include "rodem/walls.hpp"

namespace rodem {

/// Tangential parameters of a material pair.
struct PairFriction {
    double mu = 0.0;
    double kt_ratio = 2.0 / 7.0;  ///< k_t / (tangent) k_n
    double gt_ratio = 0.0;        ///< gamma_t / gamma_n
};

template <int Dim>
class Solver {
  public:
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using AngVel = typename S::AngVel;

    /// Builds the state from a validated scene; throws SceneError for what only the physics can
    /// check (a time step above the stability limit).
    explicit Solver(const Scene& scene);

    /// One velocity-Verlet step: kick + drift, force pass, kick.
    void step();

    double time() const { return t_; }
    double dt() const { return dt_; }
    long steps() const { return steps_; }
    /// Shortest contact time in the scene [s] (what the automatic time step divides).
    double contact_time_min() const { return t_c_min_; }
    /// Largest stable time step [s]: user steps above it are refused.
    double stability_limit() const { return dt_limit_; }

    Bodies<Dim>& bodies() { return bodies_; }
    const Bodies<Dim>& bodies() const { return bodies_; }
    const std::vector<Wall<Dim>>& walls() const { return walls_; }
    const NeighborList<Dim>& neighbors() const { return neighbors_; }
    /// Contacts that pushed during the last force pass (sphere pairs and sphere-wall).
    int n_active_contacts() const { return n_active_; }
    double kinetic_energy() const;
    /// Total linear and angular momentum (about the origin).
    Vec linear_momentum() const;
    AngVel angular_momentum() const;
    /// Sets the principal moments of body b directly (e.g. a triaxial test body).
    void set_inertia(int b, const typename S::Inertia& inertia);

  private:
    using NormalTable = std::variant<std::vector<LinearDashpot>, std::vector<Hertz>>;

    Bodies<Dim> bodies_;
    std::vector<Wall<Dim>> walls_;
    NeighborList<Dim> neighbors_;
    NormalTable normal_;                 ///< per material pair, n_mat x n_mat
    std::vector<PairFriction> friction_;  ///< per material pair
    int n_materials_ = 0;
    bool frictional_ = false;
    DampingMassKind damping_mass_ = DampingMassKind::contact;
    Vec gravity_ = Vec::Zero();
    double dt_ = 0.0, t_ = 0.0, t_c_min_ = 0.0, dt_limit_ = 0.0;
    long steps_ = 0;
    int n_active_ = 0;
    // Velocities predicted at the force time (v_{n+1/2} + a_n dt/2), so the dashpot sees a
    // second-order velocity instead of the half-step one.
    std::vector<Vec> v_pred_;
    std::vector<AngVel> w_pred_;
    double reject_margin_ = 0.0;

    void compute_forces();
    template <class Normal, bool Frictional, DampingMassKind DM>
    void contact_pass(const std::vector<Normal>& table);
    void choose_time_step(const Scene& scene);
};

extern template class Solver<2>;
extern template class Solver<3>;

}  // namespace rodem
