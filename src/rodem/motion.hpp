// SPDX-License-Identifier: MIT
// Motion<Dim>: the prescribed rigid motion of a wall (LIGGGHTS move/mesh: linear, rotate,
// wiggle, composed). The pose at time t is a closed form of t, never accumulated step by step:
// nothing drifts, a restart continues it bit for bit, and it is a pure function of t and the
// wall's data. A material point at x0 (its place at t = 0) is at
//   x(t) = c + d(t) + R(omega t) (x0 - c),   d(t) = v t + A sin(2 pi f t),
// c the centre it turns about (carried along by d), omega the angular velocity (a number in 2D,
// a vector in 3D: the axis through c times the rate).
#pragma once
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "rodem/space.hpp"

namespace rodem {

/// The rotation matrix by angular velocity w over time t: the one 2D/3D difference of a motion.
template <int Dim>
struct Turn;
template <>
struct Turn<2> {
    static Eigen::Matrix2d at(double w, double t) {
        const double a = w * t, c = std::cos(a), s = std::sin(a);
        Eigen::Matrix2d r;
        r << c, -s, s, c;
        return r;
    }
    static double rate(double w) { return std::abs(w); }
};
template <>
struct Turn<3> {
    static Eigen::Matrix3d at(const Eigen::Vector3d& w, double t) {
        const double n = w.norm();
        if (n == 0.0) return Eigen::Matrix3d::Identity();
        return Eigen::AngleAxisd(n * t, w / n).toRotationMatrix();
    }
    static double rate(const Eigen::Vector3d& w) { return w.norm(); }
};

template <int Dim>
struct Motion {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using AngVel = typename S::AngVel;
    using Mat = Eigen::Matrix<double, Dim, Dim>;
    Vec velocity = Vec::Zero();       ///< v [m/s]
    AngVel angular_velocity = S::zero_angvel();  ///< omega [rad/s]
    Vec center = Vec::Zero();         ///< c [m]: the point it turns about, at t = 0
    Vec amplitude = Vec::Zero();      ///< A [m] of the oscillation
    double frequency = 0.0;           ///< f [Hz] of the oscillation

    bool moving() const {
        return velocity.squaredNorm() > 0.0 || Turn<Dim>::rate(angular_velocity) > 0.0 ||
               (amplitude.squaredNorm() > 0.0 && frequency > 0.0);
    }
    bool same_as(const Motion& o) const {
        return velocity == o.velocity && angular_velocity == o.angular_velocity && center == o.center &&
               amplitude == o.amplitude && frequency == o.frequency;
    }
    /// d(t) [m].
    Vec displacement(double t) const {
        return velocity * t + amplitude * std::sin(2.0 * std::numbers::pi * frequency * t);
    }
    /// d'(t) [m/s].
    Vec translation_rate(double t) const {
        const double w = 2.0 * std::numbers::pi * frequency;
        return velocity + amplitude * (w * std::cos(w * t));
    }
    /// The centre's place at time t [m].
    Vec center_at(double t) const { return center + displacement(t); }
    Mat rotation(double t) const { return Turn<Dim>::at(angular_velocity, t); }
    /// The velocity [m/s] at time t of the wall's point now at x.
    Vec velocity_at(const Vec& x, double t) const {
        return translation_rate(t) + S::cross(angular_velocity, Vec(x - center_at(t)));
    }
    /// A bound on the speed [m/s] of any point within distance rho [m] of the centre.
    double speed_bound(double rho) const {
        return velocity.norm() + 2.0 * std::numbers::pi * frequency * amplitude.norm() +
               Turn<Dim>::rate(angular_velocity) * rho;
    }
};

}  // namespace rodem
