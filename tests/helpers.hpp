// SPDX-License-Identifier: MIT
// Shared test helpers: dimension lists and small scenes written as TOML text.
#pragma once
#include <boost/mpl/list.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>

#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

namespace rodem::test {

template <int D>
using Dim = std::integral_constant<int, D>;
using Dims = boost::mpl::list<Dim<2>, Dim<3>>;

/// A vector literal of the right length: "[x, y]" in 2D, "[x, y, z]" in 3D, with `up` the
/// vertical component (y in 2D, z in 3D).
inline std::string vec(int dim, double horizontal, double up) {
    return dim == 3 ? "[" + std::to_string(horizontal) + ", 0.0, " + std::to_string(up) + "]"
                    : "[" + std::to_string(horizontal) + ", " + std::to_string(up) + "]";
}

/// A material block; `extra` adds keys.
inline std::string material(const std::string& extra = "", double e = 0.8) {
    return "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 2.0e5\nrestitution = " + std::to_string(e) +
           "\n" + extra + "\n";
}

inline std::string floor_wall(int dim) {
    return "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + vec(dim, 0, 0) + "\nnormal = " + vec(dim, 0, 1) +
           "\n";
}

inline std::string simulation(int dim, double duration, const std::string& extra = "") {
    return "[simulation]\ndimension = " + std::to_string(dim) + "\nduration = " + std::to_string(duration) +
           "\n" + extra + "\n";
}

/// The whole file, as bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

template <int D>
Solver<D> make_solver(const std::string& text) {
    return Solver<D>(load_scene_from_string(text, "test.toml"));
}

}  // namespace rodem::test
