// SPDX-License-Identifier: MIT
#include "rodem/mesh/mesh_file.hpp"

#include <fmt/format.h>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

namespace rodem {

MeshData read_mesh_file(const std::string& path, double scale, const std::array<double, 3>& offset) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) throw std::runtime_error("no such file");
    if (!fs::is_regular_file(path, ec)) throw std::runtime_error("not a regular file");
    if (!std::ifstream(path).good()) throw std::runtime_error("cannot be opened for reading");
    Assimp::Importer importer;
    // Node transforms baked in; no other change to the geometry.
    const aiScene* sc = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
    if (!sc || !sc->HasMeshes()) {
        const std::string why = importer.GetErrorString();
        throw std::runtime_error(why.empty() ? "not a mesh file Assimp can read" : "unreadable: " + why);
    }
    MeshData m;
    std::map<std::array<double, 3>, int> index;
    auto vertex = [&](const aiVector3D& p) {
        const std::array<double, 3> x{scale * p.x + offset[0], scale * p.y + offset[1], scale * p.z + offset[2]};
        for (double c : x)
            if (!std::isfinite(c)) throw std::runtime_error("a vertex is not finite");
        const auto [it, fresh] = index.try_emplace(x, static_cast<int>(m.vertices.size()));
        if (fresh) m.vertices.push_back(x);
        return it->second;
    };
    for (unsigned k = 0; k < sc->mNumMeshes; ++k) {
        const aiMesh* mesh = sc->mMeshes[k];
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace& face = mesh->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines are no wall
            std::array<int, 3> t{};
            for (int c = 0; c < 3; ++c) t[c] = vertex(mesh->mVertices[face.mIndices[c]]);
            m.triangles.push_back(t);
        }
    }
    if (m.triangles.empty()) throw std::runtime_error("no triangles (an empty mesh)");
    std::array<double, 3> lo = m.vertices[0], hi = lo;
    for (const auto& v : m.vertices)
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
    double size = 0.0;
    for (int a = 0; a < 3; ++a) size = std::max(size, hi[a] - lo[a]);
    if (!(size >= 1e-6) || !(size <= 1e4))
        throw std::runtime_error(fmt::format("{:.3g} m across after scale and offset: not a wall between 1 um and 10 km "
                                             "(a mesh in mm needs scale = 0.001)", size));
    for (std::size_t k = 0; k < m.triangles.size(); ++k) {
        const auto& t = m.triangles[k];
        std::array<double, 3> e1{}, e2{};
        for (int a = 0; a < 3; ++a) e1[a] = m.vertices[t[1]][a] - m.vertices[t[0]][a], e2[a] = m.vertices[t[2]][a] - m.vertices[t[0]][a];
        const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
        const double area2 = std::sqrt(cx * cx + cy * cy + cz * cz);
        double l2 = 0.0;
        for (int a = 0; a < 3; ++a) l2 += e1[a] * e1[a] + e2[a] * e2[a];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area2 > 1e-10 * l2))
            throw std::runtime_error(fmt::format("triangle {} is degenerate (zero area)", k));
    }
    return m;
}

}  // namespace rodem
