// SPDX-License-Identifier: MIT
// Closest points between segments, a segment and a plane, and a segment and a convex polygon:
// the contact geometry of spherocylinders (capsules). A sphere is a segment of zero
// length, so the same code serves sphere-capsule contacts.
//
// Parallel and nearly parallel segments touch along a line. They get two contacts, at the two
// ends of their overlap interval, each with its own overlap (so a capsule lying on another or on a
// plane has rocking stiffness and damping, and as it tilts one end lifts off continuously); any
// other configuration has one contact at the closest points.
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

/// Squared distance between the segments P0 + s u and Q0 + t v (s, t in [0, 1]).
template <class Vec>
double segment_distance2(const Vec& p0, const Vec& u, const Vec& q0, const Vec& v) {
    double s = 0.0, t = 0.0;
    closest_parameters(p0, u, q0, v, s, t);
    return (Vec(p0 + s * u) - Vec(q0 + t * v)).squaredNorm();
}

/// Parameter on Q0 + t v of the point closest to x.
template <class Vec>
double project(const Vec& x, const Vec& q0, const Vec& v) {
    const double e = v.squaredNorm();
    return e > 0.0 ? std::clamp((x - q0).dot(v) / e, 0.0, 1.0) : 0.0;
}

/// Up to two contact point pairs of two segments (c_a on the first, c_b on the second); returns
/// how many.
template <class Vec>
int segment_contacts(const Vec& p0, const Vec& u, const Vec& q0, const Vec& v, Vec c_a[2], Vec c_b[2]) {
    const double a = u.squaredNorm(), e = v.squaredNorm();
    if (a > 0.0 && e > 0.0) {
        const double cos2 = u.dot(v) * u.dot(v) / (a * e);
        if (cos2 > 1.0 - 1e-4) {  // within 0.01 rad of parallel
            const double s0 = (q0 - p0).dot(u) / a, s1 = (q0 + v - p0).dot(u) / a;
            const double lo = std::max(0.0, std::min(s0, s1)), hi = std::min(1.0, std::max(s0, s1));
            if (hi - lo > 1e-9) {
                for (int k = 0; k < 2; ++k) {
                    c_a[k] = p0 + (k == 0 ? lo : hi) * u;
                    c_b[k] = q0 + project(c_a[k], q0, v) * v;
                }
                return 2;
            }
        }
    }
    double s, t;
    closest_parameters(p0, u, q0, v, s, t);
    c_a[0] = p0 + s * u;
    c_b[0] = q0 + t * v;
    return 1;
}

}  // namespace rodem::geometry
