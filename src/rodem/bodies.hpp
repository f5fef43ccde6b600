// SPDX-License-Identifier: MIT
// Bodies<Dim>: structure-of-arrays state of all rigid bodies and of the spheres they are made of.
// A body is a centre of mass with an orientation; its spheres are body-frame offsets along the
// axis, referred to by an index range (docs/model.md).
#pragma once
#include <algorithm>
#include <numeric>
#include <type_traits>
#include <vector>

#include "rodem/rod_shape.hpp"
#include "rodem/space.hpp"

namespace rodem {

template <int Dim>
struct Bodies {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    using Orientation = typename S::Orientation;
    using AngVel = typename S::AngVel;
    using Inertia = typename S::Inertia;

    // Per body.
    std::vector<int> id;                 ///< stable id, as in the scene and the outputs
    std::vector<Vec> x;                  ///< centre of mass [m]
    std::vector<Vec> v;                  ///< velocity [m/s]
    std::vector<Orientation> q;          ///< orientation (body -> world)
    std::vector<AngVel> l;               ///< angular momentum about the centre of mass, world [kg m^2/s]
    std::vector<AngVel> w;               ///< angular velocity, world [rad/s]
    std::vector<Vec> force;              ///< total force of the last force pass [N]
    std::vector<AngVel> torque;          ///< total torque of the last force pass [N m]
    std::vector<double> mass;            ///< [kg]
    std::vector<double> inv_mass;        ///< 0 for fixed bodies [1/kg]
    std::vector<Inertia> inertia;        ///< principal moments, body frame [kg m^2]
    std::vector<typename S::InvInertiaWorld> inv_inertia_world;  ///< 0 for fixed bodies
    std::vector<RodShape> shape;
    std::vector<int> material;
    /// 0: mobile; 1: fixed; 2 and 3: a ghost, the copy of a mobile (2) or fixed (3) body that
    /// another process of a distributed run owns (parallel/domain.hpp): here it takes no force
    /// and is not moved, like a fixed body, but keeps its mass and inertia for its contacts.
    std::vector<char> fixed;
    std::vector<int> first_sphere;       ///< spheres of body b: [first_sphere[b], first_sphere[b+1])
    std::vector<int> mobile;             ///< indices of the bodies that move
    std::vector<Vec> a;                  ///< unit axis, kept current with q

    // Per sphere.
    std::vector<Vec> sphere_x;           ///< centre [m]
    std::vector<double> sphere_r;        ///< radius [m]
    std::vector<double> sphere_offset;   ///< position along the body axis from the centre of mass [m]
    /// Half the core length of a swept sphere along the body axis [m]: 0 for a sphere, L/2 for
    /// the one primitive of a capsule.
    std::vector<double> sphere_half_length;
    std::vector<int> sphere_body;

    /// Every per-body and per-sphere field, listed once: reordering, saving and loading the state
    /// all go through these lists, so a new field is added here (and in Solver::add_body).
    template <class Self, class F>
    static void each_body_field(Self& s, F&& f) {
        f(s.id), f(s.x), f(s.v), f(s.q), f(s.l), f(s.w), f(s.force), f(s.torque), f(s.mass), f(s.inv_mass);
        f(s.inertia), f(s.inv_inertia_world), f(s.shape), f(s.material), f(s.fixed), f(s.a);
    }
    template <class Self, class F>
    static void each_sphere_field(Self& s, F&& f) {
        f(s.sphere_x), f(s.sphere_r), f(s.sphere_offset), f(s.sphere_half_length), f(s.sphere_body);
    }
    /// Keeps bodies order[0], order[1], ... (old indices) as the new 0, 1, ...; new_sphere[old
    /// sphere] is its new index or -1.
    void reorder(const std::vector<int>& order, std::vector<int>& new_sphere) {
        const std::size_t n_old_spheres = sphere_x.size();
        std::vector<int> spheres;
        std::vector<int> first{0};
        for (int b : order) {
            for (int k = first_sphere[b]; k < first_sphere[b + 1]; ++k) spheres.push_back(k);
            first.push_back(static_cast<int>(spheres.size()));
        }
        auto gather = [](auto& field, const std::vector<int>& from) {
            std::decay_t<decltype(field)> out;
            out.reserve(from.size());
            for (int k : from) out.push_back(field[k]);
            field = std::move(out);
        };
        each_body_field(*this, [&](auto& field) { gather(field, order); });
        each_sphere_field(*this, [&](auto& field) { gather(field, spheres); });
        new_sphere.assign(n_old_spheres, -1);
        first_sphere = std::move(first);
        mobile.clear();
        for (int b = 0; b < n_bodies(); ++b) {
            for (int k = first_sphere[b]; k < first_sphere[b + 1]; ++k) sphere_body[k] = b;
            if (!fixed[b]) mobile.push_back(b);
        }
        for (std::size_t k = 0; k < spheres.size(); ++k) new_sphere[spheres[k]] = static_cast<int>(k);
    }
    /// Whether the fields agree with each other (sizes, sphere ranges, indices): a loaded state
    /// must, before anything indexes with them.
    bool consistent() const {
        const std::size_t n = x.size(), ns = sphere_x.size();
        bool ok = true;
        each_body_field(*this, [&](const auto& field) { ok = ok && field.size() == n; });
        each_sphere_field(*this, [&](const auto& field) { ok = ok && field.size() == ns; });
        if (!ok || first_sphere.size() != n + 1 || first_sphere.front() != 0 ||
            first_sphere.back() != static_cast<int>(ns))
            return false;
        for (std::size_t b = 0; b < n; ++b) {
            if (first_sphere[b + 1] <= first_sphere[b] || shape[b].N != first_sphere[b + 1] - first_sphere[b]) return false;
            for (int k = first_sphere[b]; k < first_sphere[b + 1]; ++k)
                if (sphere_body[k] != static_cast<int>(b)) return false;
        }
        std::size_t m = 0;
        for (std::size_t b = 0; b < n; ++b)
            if (!fixed[b]) {
                if (m >= mobile.size() || mobile[m] != static_cast<int>(b)) return false;
                ++m;
            }
        return m == mobile.size();
    }

    int n_bodies() const { return static_cast<int>(x.size()); }
    int n_spheres() const { return static_cast<int>(sphere_x.size()); }
    int n_spheres_of(int b) const { return first_sphere[b + 1] - first_sphere[b]; }

    Vec axis(int b) const { return S::axis(q[b]); }
    /// Body indices in increasing id (large scenes renumber bodies; outputs list them by id).
    std::vector<int> by_id() const {
        std::vector<int> o(id.size());
        std::iota(o.begin(), o.end(), 0);
        std::sort(o.begin(), o.end(), [&](int a_, int b_) { return id[a_] < id[b_]; });
        return o;
    }

    /// Place the spheres of body b from its pose.
    void update_spheres(int b) {
        a[b] = axis(b);
        for (int k = first_sphere[b]; k < first_sphere[b + 1]; ++k) sphere_x[k] = x[b] + sphere_offset[k] * a[b];
    }
    void update_inverse_inertia(int b) {
        if (fixed[b] & 1)
            inv_inertia_world[b] = S::zero_inv_inertia();
        else
            inv_inertia_world[b] = S::inv_inertia_world(q[b], inertia[b]);
    }
};

}  // namespace rodem
