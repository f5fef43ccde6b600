// SPDX-License-Identifier: MIT
// Mesh walls: a flat triangle mesh pushes exactly as a plane, whether a body lands on a face, on
// an edge shared by two triangles or on a vertex shared by six (no double count); a mesh cube's
// convex edge and corner push once, as a plane does head on; ASCII and binary STL give the same
// walls; bad mesh files are refused with one line naming the file.
#include <fmt/format.h>

#include <boost/test/unit_test.hpp>
#include <cstdint>
#include <cstring>
#include <algorithm>
#include <fstream>

#include "helpers.hpp"

using namespace rodem;
using namespace rodem::test;
namespace fs = std::filesystem;

namespace {

using Tri = std::array<std::array<double, 3>, 3>;

fs::path temp_file(const std::string& name) { return fs::temp_directory_path() / ("rodem_mesh_test_" + name); }

void write_ascii(const fs::path& p, const std::vector<Tri>& tris) {
    std::ofstream o(p);
    o << "solid t\n";
    for (const auto& t : tris) {
        o << " facet normal 0 0 0\n  outer loop\n";
        for (const auto& v : t) o << "   vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
        o << "  endloop\n endfacet\n";
    }
    o << "endsolid t\n";
}

void write_binary(const fs::path& p, const std::vector<Tri>& tris) {
    std::ofstream o(p, std::ios::binary);
    char header[80] = "binary stl for a test";
    o.write(header, 80);
    const std::uint32_t n = static_cast<std::uint32_t>(tris.size());
    o.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : tris) {
        float f[12] = {};
        for (int v = 0; v < 3; ++v)
            for (int a = 0; a < 3; ++a) f[3 + 3 * v + a] = static_cast<float>(t[v][a]);
        o.write(reinterpret_cast<const char*>(f), 48);
        const std::uint16_t attr = 0;
        o.write(reinterpret_cast<const char*>(&attr), 2);
    }
}

/// A flat floor z = 0 over [-4, 4]^2 (mm), 4 x 4 squares each cut along a diagonal.
std::vector<Tri> floor_grid(double cell = 2.0, int half_cells = 2) {
    std::vector<Tri> t;
    for (int i = -half_cells; i < half_cells; ++i)
        for (int j = -half_cells; j < half_cells; ++j) {
            const double x0 = cell * i, y0 = cell * j, x1 = x0 + cell, y1 = y0 + cell;
            t.push_back({{{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}}});
            t.push_back({{{x0, y0, 0}, {x1, y1, 0}, {x0, y1, 0}}});
        }
    return t;
}

/// The unit cube [0, 1]^3 (mm) of 12 triangles, outward.
std::vector<Tri> cube() {
    const double c[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const int f[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    std::vector<Tri> t;
    for (const auto& q : f) t.push_back({{{c[q[0]][0], c[q[0]][1], c[q[0]][2]}, {c[q[1]][0], c[q[1]][1], c[q[1]][2]},
                                          {c[q[2]][0], c[q[2]][1], c[q[2]][2]}}});
    return t;
}

std::string mesh_wall(const fs::path& p, const std::string& extra = "") {
    return "[[wall]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"" + p.string() + "\"\nscale = 0.001\n" + extra + "\n";
}

std::string plane_wall(const std::string& point, const std::string& normal) {
    return "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + point + "\nnormal = " + normal + "\n";
}

/// A body dropped at (x, y) onto the floor `walls`, with friction, a sideways velocity and spin:
/// its centre, velocity and angular velocity after the bounce (and a while of rolling).
std::array<Eigen::Vector3d, 3> drop(const std::string& walls, double x, double y, int spheres) {
    const std::string t = simulation(3, 1.0, "gravity = [0.0, 0.0, -9.81]") + material("friction = 0.3", 0.6) + walls +
                          "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = " + std::to_string(spheres) +
                          "\nspacing = 0.5e-3\nposition = [" + std::to_string(x) + ", " + std::to_string(y) +
                          ", 0.0012]\naxis = [1.0, 0.3, 0.2]\nvelocity = [0.05, -0.03, -0.4]\nangular_velocity = "
                          "[3.0, -2.0, 5.0]\n";
    auto s = make_solver<3>(t);
    double up = -1.0;
    while (s.time() < 6e-3) s.step(), up = std::max(up, s.bodies().v[0][2]);
    BOOST_TEST_REQUIRE(up > 0.0);  // (it bounced)
    return {s.bodies().x[0], s.bodies().v[0], s.bodies().w[0]};
}

/// A body sliding fast over the floor `walls` (resting on it, friction, a sideways velocity):
/// its centre, velocity and angular velocity after a while.
std::array<Eigen::Vector3d, 3> slide(const std::string& walls, int spheres) {
    const std::string t = simulation(3, 1.0, "gravity = [0.0, 0.0, -9.81]") + material("friction = 0.3", 0.6) + walls +
                          "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = " + std::to_string(spheres) +
                          "\nspacing = 0.5e-3\nposition = [0.0001, 0.0002, 0.0005]\naxis = [1.0, 0.3, 0.0]\n"
                          "velocity = [0.3, 0.17, 0.0]\n";
    auto s = make_solver<3>(t);
    while (s.time() < 8e-3) s.step();
    return {s.bodies().x[0], s.bodies().v[0], s.bodies().w[0]};
}

}  // namespace

BOOST_AUTO_TEST_SUITE(mesh_walls)

BOOST_AUTO_TEST_CASE(sliding_over_triangles_smaller_than_the_spheres_equals_the_plane) {
    // A sphere and a rod slide 2.4 mm over a floor of 0.25 mm triangles: each sphere lists only
    // the triangles its projection can reach before the next build (MeshTopology::flat_inside),
    // and crosses many between builds' lists without losing its contact.
    const fs::path fine = temp_file("floor_slide.stl");
    write_binary(fine, floor_grid(0.25, 24));
    const std::string plane = plane_wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]");
    for (int spheres : {1, 7}) {
        const auto [xa, va, wa] = slide(plane, spheres);
        const auto [xb, vb, wb] = slide(mesh_wall(fine), spheres);
        BOOST_TEST_REQUIRE((xa.head<2>() - Eigen::Vector2d(0.0001, 0.0002)).norm() > 1e-3);  // (it slid)
        BOOST_TEST((xb - xa).norm() <= 1e-12);
        BOOST_TEST((vb - va).norm() <= 1e-9 * (va.norm() + 1e-3));
        BOOST_TEST((wb - wa).norm() <= 1e-9 * (wa.norm() + 1.0));
    }
}

BOOST_AUTO_TEST_CASE(flat_mesh_pushes_as_a_plane_on_faces_edges_and_vertices) {
    const fs::path p = temp_file("floor.stl");
    write_ascii(p, floor_grid());
    const std::string plane = plane_wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]");
    // A face, the shared edge x = 0, a diagonal edge, and the vertex at the origin (six
    // triangles) and at (2, 2) mm.
    const double spots[][2] = {{0.7e-3, 0.3e-3}, {0.0, 1.0e-3}, {1.0e-3, 1.0e-3}, {0.0, 0.0}, {2e-3, 2e-3}};
    for (int spheres : {1, 5}) {
        for (const auto& xy : spots) {
            const double x = spheres == 1 ? xy[0] : xy[0] - 0.75e-3;  // (the rod's centre sphere on the spot)
            auto run = [&](const std::string& walls) {
                const std::string t = simulation(3, 1.0, "gravity = [0.0, 0.0, -9.81]") + material("friction = 0.3", 0.6) +
                                      walls + "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = " +
                                      std::to_string(spheres) + "\nspacing = 0.5e-3\nposition = [" + std::to_string(x) +
                                      ", " + std::to_string(xy[1]) + ", 0.0008]\naxis = [1.0, 0.0, " +
                                      (spheres == 1 ? "0.0" : "0.05") + "]\nvelocity = [0.0, 0.0, -0.3]\n";
                auto s = make_solver<3>(t);
                while (s.time() < 2.5e-3) s.step();  // (it lands after about 1 ms)
                return std::pair{Eigen::Vector3d(s.bodies().v[0]), Eigen::Vector3d(s.bodies().w[0])};
            };
            const auto [v_plane, w_plane] = run(plane);
            const auto [v_mesh, w_mesh] = run(mesh_wall(p));
            BOOST_TEST_REQUIRE(v_plane.z() > 0.01);  // (it bounced)
            BOOST_TEST((v_mesh - v_plane).norm() <= 1e-9 * v_plane.norm());
            BOOST_TEST((w_mesh - w_plane).norm() <= 1e-9 * (w_plane.norm() + v_plane.norm() / 1e-3));
        }
    }
}

BOOST_AUTO_TEST_CASE(flat_mesh_with_friction_and_spin_equals_the_plane) {
    // Triangles larger than the spheres, and smaller (0.25 mm: a sphere lists only those its
    // projection onto the floor can reach before the next build, MeshTopology::flat_inside).
    const fs::path p = temp_file("floor2.stl"), fine = temp_file("floor_fine.stl");
    write_ascii(p, floor_grid());
    write_binary(fine, floor_grid(0.25, 24));
    const std::string plane = plane_wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]");
    for (const auto& floor : {p, fine})
        for (int spheres : {1, 7})
            for (const auto& xy : {std::array<double, 2>{0.0, 0.0}, {0.0, 1e-3}, {1e-3, 1e-3}}) {
                const auto [xa, va, wa] = drop(plane, xy[0], xy[1], spheres);
                const auto [xb, vb, wb] = drop(mesh_wall(floor), xy[0], xy[1], spheres);
                BOOST_TEST((xb - xa).norm() <= 1e-12);
                BOOST_TEST((vb - va).norm() <= 1e-9 * (va.norm() + 1e-3));
                BOOST_TEST((wb - wa).norm() <= 1e-9 * (wa.norm() + 1.0));
            }
}

BOOST_AUTO_TEST_CASE(cube_edge_and_corner_push_once) {
    const fs::path p = temp_file("cube.stl");
    write_binary(p, cube());
    const double r = 0.5e-3, gap = 0.2e-3, u = 0.3;
    // Head on at a plane: the reference rebound speed.
    auto bounce = [&](const std::string& walls, const Eigen::Vector3d& x0, const Eigen::Vector3d& dir) {
        const Eigen::Vector3d v0 = -u * dir;
        const std::string t = simulation(3, 1.0) + material("", 0.6) + walls +
                              fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = [{:.17g}, "
                                          "{:.17g}, {:.17g}]\nvelocity = [{:.17g}, {:.17g}, {:.17g}]\n",
                                          x0[0], x0[1], x0[2], v0[0], v0[1], v0[2]);
        auto s = make_solver<3>(t);
        while (s.time() < 2e-3) s.step();  // (it touches after about 0.7 ms)
        return Eigen::Vector3d(s.bodies().v[0]);
    };
    const Eigen::Vector3d up(0, 0, 1);
    const Eigen::Vector3d v_plane = bounce(plane_wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]"), (r + gap) * up, up);
    BOOST_TEST_REQUIRE(v_plane.z() > 0.1);
    // The edge x = 1, z = 1 (mm) along y, from the diagonal outside; the corner (1, 1, 1).
    const Eigen::Vector3d edge = Eigen::Vector3d(1, 0, 1).normalized(), corner = Eigen::Vector3d(1, 1, 1).normalized();
    const Eigen::Vector3d at_edge = Eigen::Vector3d(1e-3, 0.5e-3, 1e-3) + (r + gap) * edge;
    const Eigen::Vector3d at_corner = Eigen::Vector3d(1e-3, 1e-3, 1e-3) + (r + gap) * corner;
    const Eigen::Vector3d v_edge = bounce(mesh_wall(p), at_edge, edge);
    const Eigen::Vector3d v_corner = bounce(mesh_wall(p), at_corner, corner);
    // One contact each, head on: the plane's rebound (a double count would push twice as hard).
    BOOST_TEST(v_edge.dot(edge) == v_plane.z(), boost::test_tools::tolerance(1e-9));
    BOOST_TEST(v_corner.dot(corner) == v_plane.z(), boost::test_tools::tolerance(1e-9));
    BOOST_TEST((v_edge - v_edge.dot(edge) * edge).norm() <= 1e-9 * u);
    BOOST_TEST((v_corner - v_corner.dot(corner) * corner).norm() <= 1e-9 * u);
}

BOOST_AUTO_TEST_CASE(ascii_and_binary_stl_and_obj_give_the_same_walls) {
    const fs::path a = temp_file("cube_ascii.stl"), b = temp_file("cube_binary.stl");
    write_ascii(a, cube());
    write_binary(b, cube());
    const Scene sa = load_scene_from_string(simulation(3, 1.0) + material() + mesh_wall(a) + "[[rod]]\nmaterial = \"m\"\n"
                                            "diameter = 1e-3\nspheres = 1\nposition = [0.0, 0.0, 0.01]\n", "test.toml");
    const Scene sb = load_scene_from_string(simulation(3, 1.0) + material() + mesh_wall(b) + "[[rod]]\nmaterial = \"m\"\n"
                                            "diameter = 1e-3\nspheres = 1\nposition = [0.0, 0.0, 0.01]\n", "test.toml");
    BOOST_TEST(sa.walls[0].vertices.size() == 8u);  // welded
    BOOST_TEST(sa.walls[0].triangles.size() == 12u);
    BOOST_TEST(sa.walls[0].vertices == sb.walls[0].vertices);
    BOOST_TEST(sa.walls[0].triangles == sb.walls[0].triangles);
    // OBJ too: the same cube as 8 vertices and 12 faces.
    const fs::path obj = temp_file("cube.obj");
    {
        std::ofstream o(obj);
        for (const auto& v : sa.walls[0].vertices) o << "v " << v[0] * 1e3 << " " << v[1] * 1e3 << " " << v[2] * 1e3 << "\n";
        for (const auto& t : sa.walls[0].triangles) o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
    }
    const Scene so = load_scene_from_string(simulation(3, 1.0) + material() + mesh_wall(obj) + "[[rod]]\nmaterial = \"m\"\n"
                                            "diameter = 1e-3\nspheres = 1\nposition = [0.0, 0.0, 0.01]\n", "test.toml");
    BOOST_TEST(so.walls[0].vertices.size() == 8u);
    BOOST_TEST(so.walls[0].triangles.size() == 12u);
}

BOOST_AUTO_TEST_CASE(bad_mesh_files_are_refused) {
    const fs::path empty = temp_file("empty.stl"), junk = temp_file("junk.stl"), flat = temp_file("degenerate.stl");
    { std::ofstream(empty) << "solid e\nendsolid e\n"; }
    { std::ofstream(junk) << "this is no mesh \x01\x02\x03 at all\n"; }
    write_ascii(flat, {{{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}}});
    const fs::path good = temp_file("good.stl");
    write_ascii(good, cube());
    auto error = [&](const std::string& wall) {
        try {
            load_scene_from_string(simulation(3, 1.0) + material() + wall + "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\n"
                                   "spheres = 1\nposition = [0.0, 0.0, 0.01]\n", "test.toml");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const struct {
        std::string wall, says;
    } cases[] = {
        {mesh_wall(temp_file("missing.stl")), "no such file"},
        {mesh_wall(junk), "junk.stl"},
        {mesh_wall(empty), "empty.stl"},
        {mesh_wall(flat), "degenerate"},
        {"[[wall]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"" + good.string() + "\"\nscale = 1e9\n", "across"},
        {"[[wall]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"" + good.string() + "\"\nscale = -1.0\n", "scale"},
    };
    for (const auto& c : cases) {
        const std::string e = error(c.wall);
        BOOST_TEST_INFO(e);
        BOOST_TEST(e.rfind("test.toml:", 0) == 0);
        BOOST_TEST(e.find(c.says) != std::string::npos);
        BOOST_TEST(e.find('\n') == std::string::npos);
    }
    // A mesh is for 3D.
    const std::string e2 = [&] {
        try {
            load_scene_from_string(simulation(2, 1.0) + material() + mesh_wall(good) +
                                   "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = [0.0, 0.01]\n", "test.toml");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    }();
    BOOST_TEST(e2.find("dimension = 3") != std::string::npos);
}

BOOST_AUTO_TEST_SUITE_END()
