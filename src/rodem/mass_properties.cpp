// SPDX-License-Identifier: MIT
#include "rodem/mass_properties.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rodem {
namespace {
constexpr double pi = std::numbers::pi;

/// The union of collinear equal spheres splits into slices owned by the nearest centre: sphere k
/// owns u in [lo, hi] relative to its centre (u = x - x_k), half a spacing on each side, out to
/// the cap at the ends.
template <class F>
void for_each_owned_interval(const RodShape& shape, F&& f) {
    const double r = shape.r();
    for (int k = 0; k < shape.N; ++k) {
        const double lo = (k == 0) ? -r : -0.5 * shape.s;
        const double hi = (k == shape.N - 1) ? r : 0.5 * shape.s;
        f(shape.offset(k), lo, hi);
    }
}

/// Integrate a polynomial of degree <= 5 exactly on [a, b]: 3-point Gauss-Legendre.
template <class F>
double gauss3(F&& f, double a, double b) {
    const double c = 0.5 * (a + b), h = 0.5 * (b - a), z = std::sqrt(0.6);
    return h * (5.0 / 9.0 * f(c - h * z) + 8.0 / 9.0 * f(c) + 5.0 / 9.0 * f(c + h * z));
}
}  // namespace

MassProperties rod_mass_properties_3d(const RodShape& shape, double rho, MassModel model) {
    const double r = shape.r();
    MassProperties p;
    if (model == MassModel::sum) {
        const double m = rho * pi / 6.0 * shape.d * shape.d * shape.d;
        p.mass = shape.N * m;
        p.volume = shape.N * pi / 6.0 * shape.d * shape.d * shape.d;
        for (int k = 0; k < shape.N; ++k) {
            const double x = shape.offset(k);
            p.inertia_perp += 0.1 * m * shape.d * shape.d + m * x * x;
        }
        p.inertia_axial = shape.N * 0.1 * m * shape.d * shape.d;
        return p;
    }
    // Slice of radius rho(x): area pi rho^2, own transverse moment pi rho^4 / 4, axial pi rho^4 / 2.
    double vol = 0.0, i_perp = 0.0, i_axial = 0.0;
    for_each_owned_interval(shape, [&](double xk, double lo, double hi) {
        auto rho2 = [&](double u) { return r * r - u * u; };
        vol += gauss3([&](double u) { return pi * rho2(u); }, lo, hi);
        i_perp += gauss3(
            [&](double u) {
                const double x = xk + u;
                return pi * rho2(u) * rho2(u) / 4.0 + pi * rho2(u) * x * x;
            },
            lo, hi);
        i_axial += gauss3([&](double u) { return pi * rho2(u) * rho2(u) / 2.0; }, lo, hi);
    });
    p.volume = vol;
    p.mass = rho * vol;
    p.inertia_perp = rho * i_perp;
    p.inertia_axial = rho * i_axial;
    return p;
}

MassProperties rod_mass_properties_2d(const RodShape& shape, double rho, double t, MassModel model) {
    const double r = shape.r();
    MassProperties p;
    if (model == MassModel::sum) {
        const double m = rho * t * pi * r * r;
        p.mass = shape.N * m;
        p.volume = shape.N * pi * r * r * t;
        for (int k = 0; k < shape.N; ++k) {
            const double x = shape.offset(k);
            p.inertia_perp += 0.125 * m * shape.d * shape.d + m * x * x;
        }
        return p;
    }
    // Strip of half-height h(u) = sqrt(r^2 - u^2): area 2h, polar moment 2h x^2 + (2h)^3 / 12.
    // Antiderivatives of the powers of the circle's half-height, in closed form.
    auto w = [&](double u) { return std::sqrt(std::max(0.0, r * r - u * u)); };
    auto as = [&](double u) { return std::asin(std::clamp(u / r, -1.0, 1.0)); };
    auto f1 = [&](double u) { return 0.5 * (u * w(u) + r * r * as(u)); };           // int h
    auto fu1 = [&](double u) { return -w(u) * w(u) * w(u) / 3.0; };                 // int u h
    auto fu2 = [&](double u) {                                                       // int u^2 h
        return u / 8.0 * (2 * u * u - r * r) * w(u) + std::pow(r, 4) / 8.0 * as(u);
    };
    auto f3 = [&](double u) {                                                        // int h^3
        return u / 8.0 * (5 * r * r - 2 * u * u) * w(u) + 3.0 / 8.0 * std::pow(r, 4) * as(u);
    };
    double area = 0.0, i_polar = 0.0;
    for_each_owned_interval(shape, [&](double xk, double lo, double hi) {
        area += 2.0 * (f1(hi) - f1(lo));
        const double int_hx2 = xk * xk * (f1(hi) - f1(lo)) + 2 * xk * (fu1(hi) - fu1(lo)) +
                               (fu2(hi) - fu2(lo));
        i_polar += 2.0 * int_hx2 + 2.0 / 3.0 * (f3(hi) - f3(lo));
    });
    p.volume = area * t;
    p.mass = rho * t * area;
    p.inertia_perp = rho * t * i_polar;
    return p;
}

MassProperties capsule_mass_properties_3d(double d, double L, double rho) {
    const double r = 0.5 * d;
    const double m_cyl = rho * pi * r * r * L;
    const double m_hemi = rho * 2.0 / 3.0 * pi * r * r * r;  // one hemisphere
    MassProperties p;
    p.volume = pi * r * r * L + 4.0 / 3.0 * pi * r * r * r;
    p.mass = m_cyl + 2 * m_hemi;
    p.inertia_axial = m_cyl * r * r / 2.0 + 2 * m_hemi * 2.0 / 5.0 * r * r;
    // Hemisphere: centroid 3r/8 from its flat face; own transverse moment about the face 2/5 m r^2.
    const double hemi_perp_face = 2.0 / 5.0 * m_hemi * r * r;
    const double off = 0.5 * L;
    const double hemi_perp = hemi_perp_face + m_hemi * (off * off + 2.0 * off * 3.0 * r / 8.0);
    p.inertia_perp = m_cyl * (r * r / 4.0 + L * L / 12.0) + 2 * hemi_perp;
    return p;
}

MassProperties capsule_mass_properties_2d(double d, double L, double rho, double t) {
    const double r = 0.5 * d;
    const double m_rect = rho * t * d * L;
    const double m_half = rho * t * pi * r * r / 2.0;  // one half disk
    MassProperties p;
    p.volume = (d * L + pi * r * r) * t;
    p.mass = m_rect + 2 * m_half;
    // Half disk: polar moment about the centre of its diameter r^2/2 m; centroid 4r/(3 pi) out.
    const double off = 0.5 * L;
    const double half_polar = m_half * (r * r / 2.0 + off * off + 2.0 * off * 4.0 * r / (3.0 * pi));
    p.inertia_perp = m_rect * (L * L + d * d) / 12.0 + 2 * half_polar;
    return p;
}

}  // namespace rodem
