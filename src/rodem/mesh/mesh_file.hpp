// SPDX-License-Identifier: MIT
// Reads a triangle mesh (STL, ASCII or binary; OBJ and the other formats Assimp knows) into
// welded vertices and triangles, checked: a file that is missing, unreadable, empty or holds a
// degenerate triangle is refused with the reason.
#pragma once
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace rodem {

struct MeshData {
    std::vector<std::array<double, 3>> vertices;
    std::vector<std::array<int, 3>> triangles;
};

/// The mesh in `path`, each vertex x taken to scale x + offset; vertices at equal coordinates
/// are one vertex. Throws std::runtime_error with the reason (no file name in it).
MeshData read_mesh_file(const std::string& path, double scale, const std::array<double, 3>& offset);

}  // namespace rodem
