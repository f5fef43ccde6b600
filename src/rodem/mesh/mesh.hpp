// SPDX-License-Identifier: MIT
// Mesh: a triangle mesh wall (STL, OBJ) as the solver holds it: its triangles become walls of
// their own (one Wall per triangle, consecutive ids from first_wall), and this topology tells a
// triangle its neighbours, so that a sphere touching a shared edge or vertex gets one contact
// there, not one per triangle (LIGGGHTS deduplicates by element neighbourhood likewise).
#pragma once
#include <algorithm>
#include <array>
#include <string>
#include <vector>

namespace rodem {

struct MeshTopology {
    int first_wall = 0;  ///< wall id of triangle 0
    std::vector<std::array<int, 3>> triangles;  ///< vertex indices, edge k from corner k to k + 1
    std::vector<std::array<int, 3>> edge_neighbor;  ///< the triangle across edge k, -1 on the boundary
    std::vector<int> fan_first, fan;  ///< triangles around each vertex (compressed rows)
    std::vector<int> patch;  ///< per triangle, the lowest triangle of its coplanar connected patch
    /// Per triangle, whether every triangle around each of its corners lies in its patch and has
    /// all three edge neighbours: a sphere's contact is then this triangle's only while the
    /// sphere's projection onto the plane lies in it (Wall::mesh_defers: elsewhere a coplanar
    /// neighbour reaches closer), which the lists use to leave out the others.
    std::vector<char> flat_inside;
    double tol = 0.0;  ///< [m] points closer than this are one point (1e-9 of the mesh's size)

    /// Fills edge_neighbor, fan, patch and flat_inside from the triangles and their unit normals.
    template <class Normals>
    void connect(int n_vertices, const Normals& normal);
};

template <class Normals>
void MeshTopology::connect(int n_vertices, const Normals& normal) {
    const int nt = static_cast<int>(triangles.size());
    fan_first.assign(n_vertices + 1, 0);
    for (const auto& t : triangles)
        for (int v : t) ++fan_first[v + 1];
    for (int v = 0; v < n_vertices; ++v) fan_first[v + 1] += fan_first[v];
    fan.assign(fan_first.back(), 0);
    std::vector<int> fill(fan_first.begin(), fan_first.end() - 1);
    for (int t = 0; t < nt; ++t)
        for (int v : triangles[t]) fan[fill[v]++] = t;
    // Edge neighbours: the other triangle of the fan of corner k that has corner k + 1 too.
    edge_neighbor.assign(nt, {-1, -1, -1});
    for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const int a = triangles[t][k], b = triangles[t][(k + 1) % 3];
            for (int e = fan_first[a]; e < fan_first[a + 1]; ++e) {
                const int o = fan[e];
                if (o == t) continue;
                const auto& ot = triangles[o];
                if (ot[0] == b || ot[1] == b || ot[2] == b) {
                    edge_neighbor[t][k] = o;
                    break;
                }
            }
        }
    // Coplanar patches, named by their lowest triangle: they push a body as one floor.
    patch.resize(nt);
    for (int t = 0; t < nt; ++t) patch[t] = t;
    for (bool changed = true; changed;) {
        changed = false;
        for (int t = 0; t < nt; ++t)
            for (int o : edge_neighbor[t]) {
                if (o < 0 || normal[t].dot(normal[o]) < 1.0 - 1e-12) continue;
                const int p = std::min(patch[t], patch[o]);
                if (p < patch[t] || p < patch[o]) changed = true, patch[t] = patch[o] = p;
            }
    }
    flat_inside.assign(nt, 1);
    for (int t = 0; t < nt; ++t)
        for (int v : triangles[t])
            for (int e = fan_first[v]; e < fan_first[v + 1]; ++e) {
                const auto& en = edge_neighbor[fan[e]];
                if (patch[fan[e]] != patch[t] || en[0] < 0 || en[1] < 0 || en[2] < 0) flat_inside[t] = 0;
            }
}

}  // namespace rodem
