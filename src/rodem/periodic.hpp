// SPDX-License-Identifier: MIT
// Periodic<Dim>: a box periodic along chosen axes (issue 7: chute flows, shear studies). Bodies'
// centres are wrapped into the box; distances between spheres use the minimum image.
#pragma once
#include <array>
#include <cmath>

#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Periodic {
    using Vec = typename Space<Dim>::Vec;
    std::array<bool, Dim> axis{};  ///< periodic along this axis
    Vec lo = Vec::Zero(), hi = Vec::Zero();  ///< box bounds [m] (only periodic axes matter)
    bool any = false;

    double length(int a) const { return hi[a] - lo[a]; }
    void min_image(Vec& d) const {
        for (int a = 0; a < Dim; ++a)
            if (axis[a]) d[a] -= length(a) * std::nearbyint(d[a] / length(a));
    }
    Vec min_image_of(Vec d) const {
        min_image(d);
        return d;
    }
    void wrap(Vec& x) const {
        for (int a = 0; a < Dim; ++a)
            if (axis[a]) {
                x[a] -= length(a) * std::floor((x[a] - lo[a]) / length(a));
                if (x[a] >= hi[a]) x[a] = lo[a];  // round-off at the upper face
            }
    }
};

}  // namespace rodem
