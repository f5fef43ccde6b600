// SPDX-License-Identifier: MIT
// Periodic<Dim>: a box periodic along chosen axes (chute flows, shear studies). Bodies'
// centres are wrapped into the box; distances between spheres use the minimum image.
//
// Lees-Edwards simple shear (Allen & Tildesley, Computer Simulation of Liquids, sec. 11.3):
// flow along x (axis 0), gradient along the vertical axis g = Dim - 1, both periodic. The image
// one box up (+L_g) is displaced along x by `offset` = gamma_dot L_g t and moves gamma_dot L_g
// faster along x; a body crossing the upper face re-enters at the lower face shifted by -offset
// and with gamma_dot L_g less x velocity (and the reverse at the lower face).
#pragma once
#include <array>
#include <cmath>

#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Periodic {
    using Vec = typename Space<Dim>::Vec;
    static constexpr int flow = 0;           ///< axis of the shear velocity
    static constexpr int gradient = Dim - 1;  ///< axis of the velocity gradient (the vertical)
    std::array<bool, Dim> axis{};  ///< periodic along this axis
    Vec lo = Vec::Zero(), hi = Vec::Zero();  ///< box bounds [m] (only periodic axes matter)
    bool any = false;
    bool shear = false;       ///< Lees-Edwards boundaries across the gradient axis
    double shear_rate = 0.0;  ///< gamma_dot [1/s]
    /// x displacement of the image one box up [m]; reduced into [-L_x/2, L_x/2] only at
    /// neighbour builds, so a listed pair's image keeps its meaning between builds.
    double offset = 0.0;
    /// Box lengths along x taken off the offset by those reductions: offset + turns L_x is the
    /// whole displacement, the integral of gamma_dot L_g over time.
    double turns = 0.0;

    double length(int a) const { return hi[a] - lo[a]; }
    /// x velocity of the image one box up relative to the box [m/s].
    double image_speed() const { return shear ? shear_rate * length(gradient) : 0.0; }
    /// The shear profile's x velocity at height z [m/s]: zero at the box's mid-height.
    double profile(double z) const { return shear_rate * (z - 0.5 * (lo[gradient] + hi[gradient])); }
    /// d is a difference of two positions inside (or within a rod length of) the box, so one
    /// conditional shift suffices (no division in the pair loop).
    void min_image(Vec& d) const {
        if (shear) {
            const double l = length(gradient);
            if (d[gradient] > 0.5 * l)
                d[gradient] -= l, d[flow] -= offset;
            else if (d[gradient] < -0.5 * l)
                d[gradient] += l, d[flow] += offset;
        }
        for (int a = 0; a < Dim; ++a)
            if (axis[a] && !(shear && a == gradient)) {
                const double l = length(a);
                if (d[a] > 0.5 * l)
                    d[a] -= l;
                else if (d[a] < -0.5 * l)
                    d[a] += l;
            }
    }
    Vec min_image_of(Vec d) const {
        min_image(d);
        return d;
    }
    void wrap(Vec& x) const {
        if (shear) {
            Vec ignored = Vec::Zero(), count = Vec::Zero();
            wrap_body(x, ignored, count);
            return;
        }
        for (int a = 0; a < Dim; ++a)
            if (axis[a]) {
                x[a] -= length(a) * std::floor((x[a] - lo[a]) / length(a));
                if (x[a] >= hi[a]) x[a] = lo[a];  // round-off at the upper face
            }
    }
    /// Wraps a body's centre x with its velocity v into the box, adding the boxes it was moved
    /// down by along each axis to `count` (see unwrapped). Returns the x velocity change.
    double wrap_body(Vec& x, Vec& v, Vec& count) const {
        double dv = 0.0;
        auto along = [&](int a) {
            const double l = length(a);
            const double n = std::floor((x[a] - lo[a]) / l);
            if (n == 0.0) return 0.0;
            x[a] -= n * l;
            if (x[a] >= hi[a]) x[a] = lo[a];  // round-off at the upper face
            count[a] += n;
            return n;
        };
        if (shear) {
            const double n = along(gradient);
            if (n != 0.0) {
                // (the reduced offset keeps x exact; the turns it lacks go into the x count)
                x[flow] -= n * offset, count[flow] -= n * turns;
                dv = -n * image_speed();
                v[flow] += dv;
            }
        }
        for (int a = 0; a < Dim; ++a)
            if (axis[a] && !(shear && a == gradient)) along(a);
        return dv;
    }
    /// The unwrapped centre of a body at x with wrap counts `count`: the image in the box column
    /// it started in (with shear, that image moves with the upper boxes' offset).
    Vec unwrapped(const Vec& x, const Vec& count) const {
        Vec u = x;
        for (int a = 0; a < Dim; ++a)
            if (axis[a]) u[a] += count[a] * length(a);
        if (shear) u[flow] += count[gradient] * (offset + turns * length(flow));
        return u;
    }
    /// At a neighbour build: the offset reduced into [-L_x/2, L_x/2] (images one box along x
    /// apart are the same image).
    void reduce_offset() {
        if (!shear) return;
        const double l = length(flow), k = std::round(offset / l);
        offset -= l * k;
        turns += k;
    }
};

}  // namespace rodem
