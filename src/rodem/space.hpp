// SPDX-License-Identifier: MIT
// Space<Dim>: every type and operation that differs between 2D and 3D (docs/design.md). Physics code is
// written once against this traits type and never asks which dimension it is in at run time.
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace rodem {

template <int Dim>
struct Space;

/// 2D: disks in the x-y plane; orientation is the angle of the rod axis from +x; angular velocity
/// and torque are scalars about +z; the inertia is the polar moment.
template <>
struct Space<2> {
    static constexpr int dim = 2;
    static constexpr int n_images = 9;  ///< a periodic box and its neighbours, 3^dim
    using Vec = Eigen::Vector2d;
    using Orientation = double;  ///< [rad]
    using AngVel = double;       ///< [rad/s], also angular momentum [kg m^2/s] and torque [N m]
    using Inertia = double;      ///< principal (polar) moment [kg m^2]
    using InvInertiaWorld = double;

    static Orientation orientation_from_axis(const Vec& a) { return std::atan2(a.y(), a.x()); }
    static Vec axis(Orientation q) { return {std::cos(q), std::sin(q)}; }
    /// r x f, the out-of-plane component.
    [[gnu::always_inline]] static AngVel cross(const Vec& r, const Vec& f) { return r.x() * f.y() - r.y() * f.x(); }
    /// w x r for an out-of-plane w.
    static Vec cross(AngVel w, const Vec& r) { return {-w * r.y(), w * r.x()}; }
    static InvInertiaWorld inv_inertia_world(Orientation, const Inertia& i) { return 1.0 / i; }
    [[gnu::always_inline]] static AngVel apply(InvInertiaWorld inv_i, AngVel l) { return inv_i * l; }
    /// (r x n)^T I^-1 (r x n): how much the inertia softens a contact at r along n.
    [[gnu::always_inline]] static double rotational_compliance(InvInertiaWorld inv_i, const Vec& r, const Vec& n) {
        const double c = cross(r, n);
        return c * inv_i * c;
    }
    static AngVel zero_angvel() { return 0.0; }
    static double dot(AngVel a, AngVel b) { return a * b; }
    /// Torque-free motion over dt: exact for a planar rigid body.
    static void free_rotate(Orientation& q, AngVel l, const Inertia& i, double dt) { q += l / i * dt; }
    static Vec from_array(const double* a) { return {a[0], a[1]}; }
    /// The angular velocity of a scene's three components: the z one.
    static AngVel angvel_from_array(const double* a) { return a[2]; }
    static Inertia principal_inertia(double perp, double /*axial*/) { return perp; }
    static double inertia_perp(const Inertia& i) { return i; }
    static double inertia_axial(const Inertia&) { return 0.0; }  ///< (no rotation about the axis in 2D)
    static InvInertiaWorld zero_inv_inertia() { return 0.0; }
    /// A body frame a state may hold: a finite angle and a positive moment.
    static bool valid_frame(Orientation q, const Inertia& i) { return std::isfinite(q) && i > 0.0; }
    /// Largest absolute entry (compares world inverse inertias).
    static double max_abs(InvInertiaWorld m) { return std::abs(m); }
    /// A wall made of vertices: a segment.
    static constexpr const char* facet_kind = "segment";
    /// A random unit axis within max [rad] of pref (unit), turned in the plane; draws
    /// uniform(lo, hi) once.
    template <class Uniform>
    static Vec random_axis_near(const Vec& pref, double max, Uniform&& uniform) {
        const double a = uniform(-max, max);
        return Vec(std::cos(a) * pref.x() - std::sin(a) * pref.y(), std::sin(a) * pref.x() + std::cos(a) * pref.y());
    }
    /// Angular momentum I w of a body turned by q [kg m^2/s].
    static AngVel angular_momentum(Orientation, const Inertia& i, AngVel w) { return i * w; }
    /// Unit normal of a wall segment: its direction turned by +90 deg.
    template <class Vertices>
    static Vec wall_normal(const Vertices& v) {
        const Vec ab = v[1] - v[0];
        return Vec(-ab.y(), ab.x()).normalized();
    }
    /// Three components for the outputs (z = 0; the angular velocity about z).
    static Eigen::Vector3d xyz(const Vec& v) { return {v.x(), v.y(), 0.0}; }
    static Eigen::Vector3d angvel_xyz(AngVel w) { return {0.0, 0.0, w}; }
    /// A stretch of the wall line through p with normal n, half long each way (for drawing).
    static std::vector<Vec> plane_patch(const Vec& p, const Vec& n, double half) {
        const Vec t(-n.y(), n.x());
        return {p - half * t, p + half * t};
    }
};

/// 3D: the body frame has the rod axis along its z axis, so the principal moments of an
/// axisymmetric rod are (I_perp, I_perp, I_axial).
template <>
struct Space<3> {
    static constexpr int dim = 3;
    static constexpr int n_images = 27;  ///< a periodic box and its neighbours, 3^dim
    using Vec = Eigen::Vector3d;
    using Orientation = Eigen::Quaterniond;  ///< body -> world, unit norm
    using AngVel = Eigen::Vector3d;
    using Inertia = Eigen::Vector3d;  ///< principal moments in the body frame [kg m^2]
    using InvInertiaWorld = Eigen::Matrix3d;

    static Orientation orientation_from_axis(const Vec& a) {
        return Eigen::Quaterniond::FromTwoVectors(Vec::UnitZ(), a.normalized());
    }
    static Vec axis(const Orientation& q) { return q * Vec::UnitZ(); }
    [[gnu::always_inline]] static AngVel cross(const Vec& r, const Vec& f) { return r.cross(f); }
    static InvInertiaWorld inv_inertia_world(const Orientation& q, const Inertia& i) {
        const Eigen::Matrix3d r = q.toRotationMatrix();
        return r * i.cwiseInverse().asDiagonal() * r.transpose();
    }
    [[gnu::always_inline]] static AngVel apply(const InvInertiaWorld& inv_i, const AngVel& l) { return inv_i * l; }
    [[gnu::always_inline]] static double rotational_compliance(const InvInertiaWorld& inv_i, const Vec& r, const Vec& n) {
        const Vec c = r.cross(n);
        return c.dot(inv_i * c);
    }
    static AngVel zero_angvel() { return AngVel::Zero(); }
    static double dot(const AngVel& a, const AngVel& b) { return a.dot(b); }
    /// Torque-free motion over dt with world angular momentum l (conserved exactly).
    /// Axisymmetric bodies (I_1 = I_2) take the exact solution: H = |L|^2/(2 I_1) +
    /// L_3^2 (1/I_3 - 1/I_1)/2 splits into two commuting exact flows, a rotation about the fixed
    /// world L by |L| dt / I_1 and a rotation about the body axis by L_3 (1/I_3 - 1/I_1) dt; so the
    /// precession of a rod is exact. Triaxial bodies use the symmetric splitting
    /// R1(dt/2) R2(dt/2) R3(dt) R2(dt/2) R1(dt/2) of Dullweber, Leimkuhler and McLachlan (1997):
    /// second order, symplectic, time-reversible; each factor is an exact rotation, so |q| = 1.
    static void free_rotate(Orientation& q, const AngVel& l, const Inertia& i, double dt) {
        const double l_norm = l.norm();
        if (l_norm == 0.0) return;
        if (std::abs(i[0] - i[1]) <= 1e-12 * std::abs(i[0])) {
            const Vec l_body = q.conjugate() * l;
            const double body_angle = l_body.z() * (1.0 / i[2] - 1.0 / i[0]) * dt;
            q = Eigen::Quaterniond(Eigen::AngleAxisd(l_norm / i[0] * dt, l / l_norm)) * q *
                Eigen::Quaterniond(Eigen::AngleAxisd(body_angle, Vec::UnitZ()));
        } else {
            Vec lb = q.conjugate() * l;
            auto sub = [&](int k, double h) {
                const double angle = lb[k] / i[k] * h;
                Vec ax = Vec::Zero();
                ax[k] = 1.0;
                const Eigen::AngleAxisd rot(angle, ax);
                q = q * Eigen::Quaterniond(rot);
                lb = rot.inverse() * lb;  // body-frame L seen from the rotated frame
            };
            sub(0, 0.5 * dt);
            sub(1, 0.5 * dt);
            sub(2, dt);
            sub(1, 0.5 * dt);
            sub(0, 0.5 * dt);
        }
        q.normalize();  // round-off only: every factor above is a unit quaternion
    }
    static Vec from_array(const double* a) { return {a[0], a[1], a[2]}; }
    static AngVel angvel_from_array(const double* a) { return {a[0], a[1], a[2]}; }
    static Inertia principal_inertia(double perp, double axial) { return {perp, perp, axial}; }
    static double inertia_perp(const Inertia& i) { return i[0]; }
    static double inertia_axial(const Inertia& i) { return i[2]; }
    static InvInertiaWorld zero_inv_inertia() { return Eigen::Matrix3d::Zero(); }
    /// A body frame a state may hold: a finite unit quaternion and positive moments.
    static bool valid_frame(const Orientation& q, const Inertia& i) {
        return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= 1e-6 && i.minCoeff() > 0.0;
    }
    /// Largest absolute entry (compares world inverse inertias).
    static double max_abs(const InvInertiaWorld& m) { return m.cwiseAbs().maxCoeff(); }
    /// A wall made of vertices: a convex polygon.
    static constexpr const char* facet_kind = "polygon";
    /// A random unit axis within max [rad] of pref (unit), uniform on that cap of the sphere;
    /// draws uniform(lo, hi) twice (the cosine, then the azimuth).
    template <class Uniform>
    static Vec random_axis_near(const Vec& pref, double max, Uniform&& uniform) {
        const double c = uniform(std::cos(max), 1.0);  // uniform in cos: uniform on the cap
        const double phi = uniform(0.0, 2.0 * std::numbers::pi);
        const double sn = std::sqrt(std::max(0.0, 1.0 - c * c));
        const Vec local(sn * std::cos(phi), sn * std::sin(phi), c);
        return Eigen::Quaterniond::FromTwoVectors(Vec::UnitZ(), pref) * local;
    }
    /// Angular momentum R I R^T w of a body turned by q [kg m^2/s].
    static AngVel angular_momentum(const Orientation& q, const Inertia& i, const AngVel& w) {
        const Eigen::Matrix3d r = q.toRotationMatrix();
        return r * i.asDiagonal() * r.transpose() * w;
    }
    /// Unit normal of a convex polygon wall by Newell's method: the vertex order sets its sign.
    template <class Vertices>
    static Vec wall_normal(const Vertices& v) {
        Vec n = Vec::Zero();
        for (std::size_t k = 0; k < v.size(); ++k) n += v[k].cross(v[(k + 1) % v.size()]);
        return n.normalized();
    }
    static Eigen::Vector3d xyz(const Vec& v) { return v; }
    static Eigen::Vector3d angvel_xyz(const AngVel& w) { return w; }
    /// A square of the plane through p with normal n, half wide each way (for drawing).
    static std::vector<Vec> plane_patch(const Vec& p, const Vec& n, double half) {
        const Vec a = n.unitOrthogonal(), b = n.cross(a);
        return {p - half * (a + b), p + half * (a - b), p + half * (a + b), p - half * (a - b)};
    }
};

}  // namespace rodem
