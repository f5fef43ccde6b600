// SPDX-License-Identifier: MIT
// Walls: a flat floor cut into coplanar tiles pushes a sphere near a seam as one floor does (the
// tile whose edge the sphere overhangs leaves it to its neighbour), and a tile whose neighbour
// has been removed, or that borders a hole, pushes again with its edge.
#include <boost/test/unit_test.hpp>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {

constexpr double r = 0.5e-3;

/// A finite floor tile [x0, x1] (3D: x [x0, x1], y [-2, 2] mm) at height 0.
std::string tile(int dim, double x0, double x1, const std::string& extra = "") {
    if (dim == 2)
        return "[[wall]]\ntype = \"segment\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", 0.0], [" +
               std::to_string(x1) + ", 0.0]]\n" + extra + "\n";
    return "[[wall]]\ntype = \"polygon\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", -0.002, 0.0], [" +
           std::to_string(x1) + ", -0.002, 0.0], [" + std::to_string(x1) + ", 0.002, 0.0], [" + std::to_string(x0) +
           ", 0.002, 0.0]]\n" + extra + "\n";
}

/// One sphere at rest at horizontal position x, overlapping the floor by 5 % of its radius (so
/// a tile edge 0.2 r away is inside it), without gravity; velocity after a few steps.
template <int D>
typename Solver<D>::Vec push(const std::string& walls, double x) {
    const std::string text = simulation(D, 1e-3) + material() + walls + "[[rod]]\nmaterial = \"m\"\ndiameter = " +
                             std::to_string(2 * r) + "\nspheres = 1\nposition = " + vec(D, x, 0.95 * r) + "\n";
    auto solver = make_solver<D>(text);
    for (int k = 0; k < 3; ++k) solver.step();
    return solver.bodies().v[0];
}

}  // namespace

BOOST_AUTO_TEST_SUITE(walls)

BOOST_AUTO_TEST_CASE_TEMPLATE(tiles_push_as_one_floor, T, Dims) {
    constexpr int D = T::value;
    const auto one = push<D>(tile(D, -0.002, 0.002), 0.2 * r);
    BOOST_TEST_REQUIRE(one[D - 1] > 0.0);
    // The sphere overhangs the left tile's edge by 0.2 r: without the seam rule that edge adds
    // a second contact of almost the same force.
    for (double x : {0.2 * r, -0.2 * r, 0.0}) {
        const auto tiled = push<D>(tile(D, -0.002, 0.0) + tile(D, 0.0, 0.002), x);
        BOOST_TEST(tiled[D - 1] == one[D - 1], boost::test_tools::tolerance(1e-9));
        BOOST_TEST(std::abs(tiled[0]) <= 1e-12 * one[D - 1]);
    }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(removed_neighbour_returns_the_edge, T, Dims) {
    constexpr int D = T::value;
    const auto one = push<D>(tile(D, -0.002, 0.002), 0.2 * r);
    // The right tile is gone before the first force pass: the sphere at x = 0.2 r hangs over
    // the left tile's edge, which pushes it up and outwards (+x).
    const auto edge = push<D>(tile(D, -0.002, 0.0) + tile(D, 0.0, 0.002, "remove_at = 1e-9"), 0.2 * r);
    BOOST_TEST(edge[D - 1] > 0.0);
    BOOST_TEST(edge[D - 1] < one[D - 1]);
    BOOST_TEST(edge[0] > 0.0);
}

BOOST_AUTO_TEST_CASE(tile_sharing_part_of_an_edge) {
    // 3D: a strip y in [0, 2] mm along x in [-2, 2] mm, and a tile x in [-2, 0], y in [-2, 0] mm
    // under half of its lower edge (an outlet's corner: the other half borders a hole).
    auto rect = [](double x0, double x1, double y0, double y1) {
        return "[[wall]]\ntype = \"polygon\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", " +
               std::to_string(y0) + ", 0.0], [" + std::to_string(x1) + ", " + std::to_string(y0) + ", 0.0], [" +
               std::to_string(x1) + ", " + std::to_string(y1) + ", 0.0], [" + std::to_string(x0) + ", " +
               std::to_string(y1) + ", 0.0]]\n";
    };
    const std::string walls = rect(-0.002, 0.002, 0.0, 0.002) + rect(-0.002, 0.0, -0.002, 0.0);
    auto at = [&](double x, double y, const std::string& w) {
        const std::string text = simulation(3, 1e-3) + material() + w + "[[rod]]\nmaterial = \"m\"\ndiameter = " +
                                 std::to_string(2 * r) + "\nspheres = 1\nposition = [" + std::to_string(x) + ", " +
                                 std::to_string(y) + ", " + std::to_string(0.95 * r) + "]\n";
        auto solver = make_solver<3>(text);
        for (int k = 0; k < 3; ++k) solver.step();
        return Solver<3>::Vec(solver.bodies().v[0]);
    };
    const auto one = at(-0.001, -0.2 * r, rect(-0.002, 0.002, -0.002, 0.002));
    const auto tiled = at(-0.001, -0.2 * r, walls);  // over the tile, by the strip's shared edge
    BOOST_TEST(tiled.z() == one.z(), boost::test_tools::tolerance(1e-9));
    BOOST_TEST(std::abs(tiled.y()) <= 1e-12 * one.z());
    const auto hole = at(0.001, -0.2 * r, walls);  // over the hole: the strip's edge pushes
    BOOST_TEST(hole.z() > 0.0);
    BOOST_TEST(hole.z() < one.z());
    BOOST_TEST(hole.y() < 0.0);
}

BOOST_AUTO_TEST_SUITE_END()
