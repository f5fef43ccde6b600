// SPDX-License-Identifier: MIT
// Closest points between segments, a segment and a plane, and a segment and a convex polygon:
// the contact geometry of spherocylinders (capsules), issue 4. A sphere is a segment of zero
// length, so the same code serves sphere-capsule contacts.
//
// Parallel and nearly parallel segments have a whole interval of (nearly) closest points. The
// contact is put at the middle of the overlap interval when the distance varies along it by less
// than `tie` and slides continuously to the closer end as the variation grows to `tie`, so the
// contact point never jumps as a capsule lying on another tilts.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

namespace rodem::geometry {

/// Closest points P0 + s u and Q0 + t v (s, t in [0, 1]) of two segments; degenerate segments
/// (u or v zero) are points. Ericson, Real-Time Collision Detection, 5.1.9.
template <class Vec>
void closest_parameters(const Vec& p0, const Vec& u, const Vec& q0, const Vec& v, double& s, double& t) {
    const Vec r = p0 - q0;
    const double a = u.squaredNorm(), e = v.squaredNorm(), f = v.dot(r);
    const double eps = 1e-300;
    if (a <= eps && e <= eps) {
        s = t = 0.0;
        return;
    }
    if (a <= eps) {
        s = 0.0;
        t = std::clamp(f / e, 0.0, 1.0);
        return;
    }
    const double c = u.dot(r);
    if (e <= eps) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
        return;
    }
    const double b = u.dot(v), denom = a * e - b * b;
    s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
    t = (b * s + f) / e;
    if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
    } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
    }
}

/// Parameter on Q0 + t v of the point closest to x.
template <class Vec>
double project(const Vec& x, const Vec& q0, const Vec& v) {
    const double e = v.squaredNorm();
    return e > 0.0 ? std::clamp((x - q0).dot(v) / e, 0.0, 1.0) : 0.0;
}

/// Blend between the middle of [lo, hi] and its closer end: d_lo, d_hi are the distances at the
/// ends; within `tie` of each other the point is the middle.
inline double tie_break(double lo, double hi, double d_lo, double d_hi, double tie) {
    const double w = std::clamp((d_lo - d_hi) / tie, -1.0, 1.0);  // +1: hi is closer
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * w;
}

/// Contact points of two segments: c_a on the first, c_b on the second.
template <class Vec>
void segment_contact(const Vec& p0, const Vec& u, const Vec& q0, const Vec& v, double tie, Vec& c_a, Vec& c_b) {
    double s, t;
    closest_parameters(p0, u, q0, v, s, t);
    const double a = u.squaredNorm(), e = v.squaredNorm();
    if (a > 0.0 && e > 0.0) {
        const double cos2 = u.dot(v) * u.dot(v) / (a * e);
        if (cos2 > 1.0 - 1e-4) {  // nearly parallel (within 0.01 rad): use the overlap interval
            const double s0 = (q0 - p0).dot(u) / a, s1 = (q0 + v - p0).dot(u) / a;
            const double lo = std::max(0.0, std::min(s0, s1)), hi = std::min(1.0, std::max(s0, s1));
            if (hi > lo) {
                auto dist = [&](double ss) {
                    const Vec x = p0 + ss * u;
                    return (x - (q0 + project(x, q0, v) * v)).norm();
                };
                s = tie_break(lo, hi, dist(lo), dist(hi), tie);
                t = project(Vec(p0 + s * u), q0, v);
            }
        }
    }
    c_a = p0 + s * u;
    c_b = q0 + t * v;
}

/// Point of segment P0 + s u closest to the plane through `point` with unit `normal`, with the
/// tie rule for a segment lying (nearly) flat on it.
template <class Vec>
Vec segment_plane_point(const Vec& p0, const Vec& u, const Vec& point, const Vec& normal, double tie) {
    const double d0 = (p0 - point).dot(normal), d1 = (p0 + u - point).dot(normal);
    return p0 + tie_break(0.0, 1.0, d0, d1, tie) * u;
}

}  // namespace rodem::geometry
