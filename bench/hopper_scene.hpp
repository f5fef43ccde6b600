// SPDX-License-Identifier: MIT
// The 3D hopper of data/hopper_3d.toml, packed instead of poured: shared by bench_hopper and
// bench_micro. Only the public API is used (load_scene, Scene, Solver::overlaps_anything).
//
// The scene file is loaded with --scale's override (simulation.scale = S), so walls, outlet and
// sink are those `rodem run data/hopper_3d.toml --scale S` uses. Its source is dropped; instead
// the hopper is filled bottom-up with a jittered "log pile" of the source's rod shape (or of
// another model with the same length and diameter): horizontal rods, layers alternately along x
// and y, 0.02 d gaps, rods kept only where every sphere clears every wall by the gap (tested with
// a probe Solver that holds the walls only). A short settle under gravity then loads the bed.
#pragma once
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rodem/run/insert.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/scene/scene_toml.hpp"
#include "rodem/solver.hpp"

#ifndef RODEM_SOURCE_DIR
#define RODEM_SOURCE_DIR "."
#endif

namespace rodem::bench {

inline std::string default_hopper_toml() { return std::string(RODEM_SOURCE_DIR) + "/data/hopper_3d.toml"; }

/// A rod model at a given centre-to-centre length L and diameter d (docs/model.md).
struct ModelChoice {
    std::string name;  ///< as given: superposed, superposed:0.75, bumpy, spherocylinder
    RodModel model = RodModel::superposed;
    double alpha = 0.5;  ///< overlap ratio actually used (1 for the capsule)
    int spheres = 1;     ///< N (1 primitive for the capsule)
    double spacing = 0.0, length = 0.0;
};

/// `model` is "superposed" (the scene's own spacing), "superposed:ALPHA", "bumpy" or
/// "spherocylinder"; L [m] the end-sphere centre distance, s0 the scene's spacing.
inline ModelChoice choose_model(const std::string& model, double d, double L, double s0) {
    ModelChoice m;
    m.name = model;
    auto sphere_rod = [&](double s_wanted, RodModel kind) {
        const long intervals = std::max(1L, std::lround(L / s_wanted));
        m.model = kind;
        m.spheres = static_cast<int>(intervals) + 1;
        m.spacing = L / static_cast<double>(intervals);
        m.alpha = 1.0 - m.spacing / d;
        if (std::abs(m.alpha) < 1e-12) m.alpha = 0.0;  // bumpy: s = d up to rounding
        if (kind == RodModel::bumpy && std::abs(m.spacing - d) > 1e-9 * d)
            throw std::runtime_error(fmt::format("bumpy rods need L/d integer; L/d = {:.4g} (set length_d=)", L / d));
        if (std::abs(m.spacing - s_wanted) > 0.02 * s_wanted)
            fmt::print(stderr, "note: {}: spacing {:.4g} mm instead of {:.4g} mm to fit L = {:.4g} mm (alpha {:.3f})\n",
                       model, m.spacing * 1e3, s_wanted * 1e3, L * 1e3, m.alpha);
    };
    if (model == "superposed") {
        sphere_rod(s0, RodModel::superposed);
    } else if (model.rfind("superposed:", 0) == 0) {
        const double a = std::stod(model.substr(11));
        if (!(a > 0.0 && a < 1.0)) throw std::runtime_error("superposed:ALPHA needs 0 < ALPHA < 1");
        sphere_rod(d * (1.0 - a), RodModel::superposed);
    } else if (model == "bumpy") {
        sphere_rod(d, RodModel::bumpy);
    } else if (model == "spherocylinder") {
        m.model = RodModel::spherocylinder;
        m.spheres = 1;
        m.spacing = d;
        m.length = L;
        m.alpha = 1.0;
    } else {
        throw std::runtime_error("model must be superposed, superposed:ALPHA, bumpy or spherocylinder (got " + model + ")");
    }
    return m;
}

struct HopperOptions {
    std::string toml = default_hopper_toml();
    long spheres = 3000;       ///< target number of spheres (primitives); sets --scale and the rod count
    long rods = 0;             ///< > 0: this many rods instead (same fill whatever the model)
    std::string model = "superposed";
    double length_d = 0.0;     ///< L/d of the rods; 0 = the scene's own
    std::uint64_t seed = 7;
    bool open = false;         ///< outlet plate removed when the timing starts (discharge); else closed
    std::vector<std::string> overrides;  ///< extra `key=value` for load_scene (as rodem run --set)
};

struct HopperBed {
    Scene scene;
    ModelChoice model;
    double scale = 1.0;   ///< the --scale factor used
    long rods = 0;
    int plate = -1;       ///< index of the wall removed to open the outlet (-1: none)
    double sink = 0.0;    ///< rods whose centre falls below this are discharged [m]
};

namespace detail {

inline Vec3 sub3(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 cross3(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// Distance from o along the unit direction u to the nearest polygon wall it crosses (inf: none).
inline double ray_to_walls(const std::vector<WallSpec>& walls, const Vec3& o, const Vec3& u) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& w : walls) {
        if (w.type != WallKind::facet || w.vertices.size() < 3) continue;
        Vec3 n{0, 0, 0};
        const std::size_t nv = w.vertices.size();
        for (std::size_t k = 0; k < nv; ++k) {
            const Vec3 c = cross3(w.vertices[k], w.vertices[(k + 1) % nv]);
            for (int a = 0; a < 3; ++a) n[a] += c[a];
        }
        const double den = dot3(n, u);
        if (std::abs(den) < 1e-14 * std::sqrt(dot3(n, n))) continue;
        const double t = dot3(n, sub3(w.vertices[0], o)) / den;
        if (!(t > 0.0) || t >= best) continue;
        const Vec3 p{o[0] + t * u[0], o[1] + t * u[1], o[2] + t * u[2]};
        bool inside = true;
        for (std::size_t k = 0; k < nv && inside; ++k) {
            const Vec3 e = sub3(w.vertices[(k + 1) % nv], w.vertices[k]);
            inside = dot3(cross3(e, sub3(p, w.vertices[k])), n) >= -1e-12 * dot3(n, n);
        }
        if (inside) best = t;
    }
    return best;
}

/// What the packing needs of the scaled scene: the rod to pack, its diameter and axis length [m].
struct PackedRod {
    RodSpec proto;
    double d = 0.0, L = 0.0;
};

/// The hopper scene at the scale that gives about opt.spheres spheres at the scene's own fill
/// (the source's rod count), without its sources and rods and with the outlet plate closed; sets
/// bed's model, rods, scale, sink and plate.
inline Scene scaled_hopper(const HopperOptions& opt, HopperBed& bed, PackedRod& rod) {
    const Scene base = load_scene(opt.toml, opt.overrides);
    if (base.sources.empty()) throw std::runtime_error(opt.toml + ": no [[source]] to take the rod shape and count from");
    if (base.simulation.dimension != 3) throw std::runtime_error(opt.toml + ": not a 3D scene");
    const SourceSpec& src0 = base.sources.front();
    rod.d = src0.rod.diameter;
    const double L0 = src0.rod.model == RodModel::spherocylinder ? src0.rod.length
                                                                 : (src0.rod.spheres - 1) * src0.rod.spacing;
    rod.L = opt.length_d > 0.0 ? opt.length_d * rod.d : L0;
    bed.model = choose_model(opt.model, rod.d, rod.L, src0.rod.spacing > 0 ? src0.rod.spacing : rod.d);
    // Rod count: spheres / N; container scale: rods / the scene's rods (same fill height).
    bed.rods = opt.rods > 0 ? opt.rods : std::max(1L, std::lround(static_cast<double>(opt.spheres) / bed.model.spheres));
    long scene_rods = 0;
    for (const auto& s : base.sources) scene_rods += s.total();
    bed.scale = static_cast<double>(bed.rods) / static_cast<double>(scene_rods);
    std::vector<std::string> ov = opt.overrides;
    ov.push_back(fmt::format("simulation.scale={:.17g}", bed.scale));
    Scene scene = load_scene(opt.toml, ov);
    RodSpec& proto = rod.proto;
    proto = scene.sources.front().rod;
    proto.model = bed.model.model;
    proto.spheres = bed.model.spheres;
    proto.spacing = bed.model.spacing;
    proto.length = bed.model.length;
    proto.velocity = {0, 0, 0};
    scene.sources.clear();
    scene.rods.clear();
    scene.expected_rods.assign(1, proto);
    scene.output = OutputSpec{};
    bed.sink = scene.simulation.sink;
    // The wall that opens the outlet: the one with a finite remove_at (the closing plate).
    for (std::size_t i = 0; i < scene.walls.size(); ++i)
        if (std::isfinite(scene.walls[i].remove_at)) {
            bed.plate = static_cast<int>(i);
            scene.walls[i].remove_at = std::numeric_limits<double>::infinity();  // closed while packing/settling
        }
    return scene;
}

/// The lowest layer's height: just above the lowest wall vertex that is not the plate.
inline double lowest_layer(const Scene& scene, int plate, double r, double gap) {
    double zmin = 1e300;
    for (std::size_t i = 0; i < scene.walls.size(); ++i)
        if (static_cast<int>(i) != plate)
            for (const auto& v : scene.walls[i].vertices) zmin = std::min(zmin, v[2]);
    return zmin < 1e299 ? zmin + r + gap : r + gap;
}

/// Packs bed.rods rods into the scene: layers alternately along x and y, rows across the
/// container's width at each height, jittered, each rod kept only where its spheres clear the
/// walls (tested with the solver's own geometry).
inline void pack_log_pile(Scene& scene, const HopperBed& bed, const PackedRod& rod, std::uint64_t seed) {
    const RodSpec& proto = rod.proto;
    const double d = rod.d, L = rod.L;
    // Probe: the walls only, to test sphere-wall clearance with the solver's own geometry.
    Solver<3> probe(scene);
    const double r = 0.5 * d, gap = 0.02 * d;
    const double pitch = d + gap;                     // rows and layers
    const double len = L + d;                         // tip to tip
    const double seg = len + 0.1 * d;                 // rods along a row
    const double jit = 0.1 * gap, ang = 0.2 * gap / (0.5 * len);
    Rng rng(seed);
    // Points along the axis whose spheres of radius r must clear the walls: the sphere centres,
    // or for the capsule points at most r/2 apart along its core.
    std::vector<double> probe_offsets;
    if (bed.model.model == RodModel::spherocylinder) {
        const int n = std::max(2, static_cast<int>(std::ceil(L / (0.5 * r))) + 1);
        for (int k = 0; k < n; ++k) probe_offsets.push_back(-0.5 * L + L * k / (n - 1));
    } else {
        for (int k = 0; k < proto.spheres; ++k) probe_offsets.push_back((k - 0.5 * (proto.spheres - 1)) * proto.spacing);
    }
    auto clear = [&](const Solver<3>::Vec& x, const Solver<3>::Vec& a) {
        for (double off : probe_offsets)
            if (probe.overlaps_anything(x + off * a, r, gap)) return false;
        return true;
    };
    long placed = 0;
    double z = lowest_layer(scene, bed.plate, r, gap);
    for (int layer = 0; placed < bed.rods; ++layer, z += pitch) {
        const bool along_x = layer % 2 == 0;
        // Half-widths of the container at this height, along and across the rods.
        const Vec3 o{0, 0, z};
        const Vec3 ex{1, 0, 0}, mex{-1, 0, 0}, ey{0, 1, 0}, mey{0, -1, 0};
        const double hx = std::min(ray_to_walls(scene.walls, o, ex), ray_to_walls(scene.walls, o, mex));
        const double hy = std::min(ray_to_walls(scene.walls, o, ey), ray_to_walls(scene.walls, o, mey));
        if (!std::isfinite(hx) || !std::isfinite(hy))
            throw std::runtime_error(fmt::format("hopper full at z = {:.4g} m with {} of {} rods placed", z, placed, bed.rods));
        const double h_along = along_x ? hx : hy, h_across = along_x ? hy : hx;
        const int rows = std::max(0, static_cast<int>(std::floor((2.0 * h_across - d) / pitch)) + 1);
        const int per_row = std::max(0, static_cast<int>(std::floor((2.0 * h_along - len) / seg)) + 1);
        for (int row = 0; row < rows && placed < bed.rods; ++row)
            for (int c = 0; c < per_row && placed < bed.rods; ++c) {
                const double across = (row - 0.5 * (rows - 1)) * pitch + rng.uniform(-jit, jit);
                const double along = (c - 0.5 * (per_row - 1)) * seg + rng.uniform(-jit, jit);
                const double th = rng.uniform(-ang, ang);
                Solver<3>::Vec x, a;
                if (along_x)
                    x = {along, across, z + rng.uniform(-jit, jit)}, a = {std::cos(th), std::sin(th), 0.0};
                else
                    x = {across, along, z + rng.uniform(-jit, jit)}, a = {std::sin(th), std::cos(th), 0.0};
                if (!clear(x, a)) continue;
                RodSpec placed_rod = proto;
                for (int k = 0; k < 3; ++k) placed_rod.position[k] = x[k], placed_rod.axis[k] = a[k];
                scene.rods.push_back(placed_rod);
                ++placed;
            }
    }
}

}  // namespace detail

/// Loads the hopper scene at the scale that gives about opt.spheres spheres at the scene's own
/// fill (the source's rod count), and packs that many rods into it.
inline HopperBed make_hopper_bed(const HopperOptions& opt) {
    HopperBed bed;
    detail::PackedRod rod;
    Scene scene = detail::scaled_hopper(opt, bed, rod);
    detail::pack_log_pile(scene, bed, rod, opt.seed);
    scene.expected_rods.clear();
    bed.scene = std::move(scene);
    return bed;
}

}  // namespace rodem::bench
