// SPDX-License-Identifier: MIT
// The solver's walls from the scene's: planes and facets one to one, a mesh one wall per
// triangle with its topology; each with its motion, placed at time 0.
#pragma once
#include <memory>
#include <vector>

#include "rodem/scene/scene.hpp"
#include "rodem/walls.hpp"

namespace rodem {

template <int Dim>
std::vector<Wall<Dim>> make_walls(const std::vector<WallSpec>& specs) {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    auto vec = [](const Vec3& a) { return Vec(S::from_array(a.data())); };
    std::vector<Wall<Dim>> walls;
    for (std::size_t i = 0; i < specs.size(); ++i) {
        const WallSpec& ws = specs[i];
        Motion<Dim> motion;
        motion.velocity = vec(ws.velocity);
        motion.angular_velocity = S::angvel_from_array(ws.angular_velocity.data());
        motion.center = vec(ws.center);
        motion.amplitude = vec(ws.oscillation_amplitude);
        motion.frequency = ws.oscillation_frequency;
        Wall<Dim> w;
        w.material = ws.material;
        w.remove_at = ws.remove_at;
        w.kind = ws.type;
        w.spec = static_cast<int>(i);
        auto add = [&](Wall<Dim>& wall) {
            wall.id = static_cast<int>(walls.size());
            wall.set_motion(motion);
            walls.push_back(std::move(wall));
        };
        if (ws.is_mesh()) {
            auto topo = std::make_shared<MeshTopology>();
            topo->first_wall = static_cast<int>(walls.size());
            topo->triangles = ws.triangles;
            std::vector<Vec> normals;
            Vec lo = vec(ws.vertices[0]), hi = lo;
            for (const auto& v : ws.vertices) lo = lo.cwiseMin(vec(v)), hi = hi.cwiseMax(vec(v));
            topo->tol = 1e-9 * (hi - lo).norm();
            for (const auto& t : ws.triangles) {
                std::vector<Vec> v{vec(ws.vertices[t[0]]), vec(ws.vertices[t[1]]), vec(ws.vertices[t[2]])};
                normals.push_back(S::wall_normal(v));
            }
            topo->connect(static_cast<int>(ws.vertices.size()), normals);
            for (std::size_t k = 0; k < ws.triangles.size(); ++k) {
                Wall<Dim> tw = w;
                const auto& t = ws.triangles[k];
                tw.vertices = {vec(ws.vertices[t[0]]), vec(ws.vertices[t[1]]), vec(ws.vertices[t[2]])};
                tw.point = tw.vertices[0];
                tw.normal = normals[k];
                tw.mesh = topo;
                tw.tri = static_cast<int>(k);
                add(tw);
            }
        } else if (ws.type == WallKind::plane) {
            w.point = vec(ws.point);
            w.normal = vec(ws.normal).normalized();
            add(w);
        } else {
            for (const auto& v : ws.vertices) w.vertices.push_back(vec(v));
            w.point = w.vertices[0];
            w.normal = S::wall_normal(w.vertices);
            add(w);
        }
    }
    mark_seams(walls);
    return walls;
}

}  // namespace rodem
