// SPDX-License-Identifier: MIT
// The cost of a wall contact on a large triangle mesh against a plane: a layer of spheres resting
// on a floor that is either one plane or a flat binary-STL mesh of n triangles (default 1e5),
// stepped alike; the median step time of repeats, per wall contact listed. Usage:
//   bench_mesh [triangles=100000] [half_width=0.05] [spheres=4096] [steps=400] [repeats=5]
// Prints one CSV row per floor: floor,triangles,spheres,wall_contacts (listed),seconds_per_step,
// ns_per_wall_contact (listed), ns_per_sphere. With the default 0.05 m the triangles (0.45 mm) are
// smaller than the spheres (1 mm): within reach of a sphere are about 16 of them, of which it
// lists the few its projection onto the floor can reach before the next build.
#include <fmt/format.h>

#include <cstdint>
#include <fstream>

#include "common.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

using namespace rodem;

namespace {

/// A flat square mesh z = 0 over [-h, h]^2 of about n triangles, as binary STL.
void write_floor(const std::string& path, long n, double h) {
    const long m = std::max(1L, static_cast<long>(std::sqrt(n / 2.0)));
    std::ofstream o(path, std::ios::binary);
    char header[80] = "rodem bench floor";
    o.write(header, 80);
    const std::uint32_t count = static_cast<std::uint32_t>(2 * m * m);
    o.write(reinterpret_cast<const char*>(&count), 4);
    auto tri = [&](float x0, float y0, float x1, float y1, float x2, float y2) {
        const float f[12] = {0, 0, 1, x0, y0, 0, x1, y1, 0, x2, y2, 0};
        o.write(reinterpret_cast<const char*>(f), 48);
        const std::uint16_t a = 0;
        o.write(reinterpret_cast<const char*>(&a), 2);
    };
    const double s = 2.0 * h / static_cast<double>(m);
    for (long i = 0; i < m; ++i)
        for (long j = 0; j < m; ++j) {
            // Each grid point rounded once, as a CAD export writes a shared vertex: the cells meet.
            auto at = [&](long k) { return static_cast<float>(-h + s * static_cast<double>(k)); };
            const float x0 = at(i), y0 = at(j), x1 = at(i + 1), y1 = at(j + 1);
            tri(x0, y0, x1, y0, x1, y1), tri(x0, y0, x1, y1, x0, y1);
        }
}

std::string scene(const std::string& floor, long spheres) {
    std::string t = "[simulation]\ndimension = 3\nduration = 1.0\ngravity = [0.0, 0.0, -9.81]\n"
                    "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 2.0e5\nrestitution = 0.5\nfriction = 0.3\n" +
                    floor;
    const long side = static_cast<long>(std::sqrt(static_cast<double>(spheres)));
    const double pitch = 1.2e-3;
    for (long i = 0; i < side; ++i)
        for (long j = 0; j < side; ++j)
            t += fmt::format("[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = [{:.9g}, {:.9g}, 0.000499]\n",
                             (i - 0.5 * side) * pitch, (j - 0.5 * side) * pitch);
    return t;
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args(argc, argv);
    const long n_tri = args.integer("triangles", 100000);
    const long spheres = args.integer("spheres", 4096);
    const long steps = args.integer("steps", 400);
    const long repeats = args.integer("repeats", 5);
    const double h = args.num("half_width", 0.05);  // [m]: the mesh's triangles are about 2 h / sqrt(n / 2) wide
    const std::string stl = (std::filesystem::temp_directory_path() / "rodem_bench_floor.stl").string();
    write_floor(stl, n_tri, h);
    const std::string plane = "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n";
    const std::string mesh = "[[wall]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"" + stl + "\"\n";
    fmt::print("floor,triangles,spheres,wall_contacts,seconds_per_step,ns_per_wall_contact,ns_per_sphere\n");
    for (const auto& [name, floor] : {std::pair{"plane", plane}, std::pair{"mesh", mesh}}) {
        Solver<3> s(load_scene_from_string(scene(floor, spheres), "bench.toml"));
        for (int k = 0; k < 50; ++k) s.step();
        std::vector<double> times;
        for (long r = 0; r < repeats; ++r) {
            const double t0 = bench::now_s();
            for (long k = 0; k < steps; ++k) s.step();
            times.push_back((bench::now_s() - t0) / static_cast<double>(steps));
        }
        const double per_step = bench::median(times);
        const auto n_wall = static_cast<double>(s.neighbors().wall_contacts.size());
        fmt::print("{},{},{},{},{:.4g},{:.4g},{:.4g}\n", name,
                   std::string(name) == "mesh" ? static_cast<long>(s.walls().size()) : 0L, s.bodies().n_spheres(),
                   static_cast<long>(n_wall), per_step, per_step / n_wall * 1e9, per_step / s.bodies().n_spheres() * 1e9);
    }
    return 0;
}
