// SPDX-License-Identifier: MIT
// Scene: the plain-data description of a simulation, as loaded from TOML (scene_toml.hpp).
// Vectors are stored with three components; in 2D the third is 0 (and must be absent in the file).
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rodem/mass_properties.hpp"

namespace rodem {

using Vec3 = std::array<double, 3>;

/// Bad input: carries `file:line: key: problem`, reported as one line with exit code 2.
struct SceneError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// The mass a contact's damping is tuned to: `contact`, the effective mass at the contact point,
/// shared by the contacts two bodies have at once (compound contacts); `body`, the bodies' own
/// masses, as most codes do; `isolated`, the effective mass at the contact point with every sphere
/// contact tuned alone (the classic multi-sphere damping, kept for comparison).
enum class DampingMassKind { contact, body, isolated };
/// The keyword of each policy (material `damping_mass`), in the enum's order.
inline constexpr const char* damping_mass_keywords[] = {"contact", "body", "isolated"};
inline const char* keyword(DampingMassKind k) { return damping_mass_keywords[static_cast<int>(k)]; }

struct MaterialSpec {
    std::string name;
    double density = 0.0;  ///< [kg/m^3]
    std::string contact = "linear";  ///< the normal law's keyword (contact/normal_laws.hpp)
    double stiffness = 0.0;       ///< linear k_n [N/m]
    double youngs_modulus = 0.0;  ///< Hertz E [Pa]
    double poisson_ratio = 0.3;   ///< Hertz nu
    double restitution = 1.0;     ///< e in (0, 1]
    double friction = 0.0;        ///< mu >= 0
    DampingMassKind damping_mass = DampingMassKind::contact;
    /// k_t / k_n; default 2/7 (linear: tangential and normal periods of a sphere match) or, for
    /// Hertz, Mindlin's 2(1 - nu)/(2 - nu) of the tangent normal stiffness. Negative = default.
    double tangential_stiffness_ratio = -1.0;
    double tangential_damping_ratio = 0.0;  ///< gamma_t / gamma_n
    int line = 0;
};

enum class RodModel { bumpy, superposed, sphere, spherocylinder };

struct RodSpec {
    int material = 0;
    RodModel model = RodModel::superposed;
    double diameter = 0.0;  ///< d [m]
    int spheres = 1;        ///< N
    double spacing = 0.0;   ///< s [m]
    double length = 0.0;    ///< spherocylinder core length L [m]
    MassModel mass_properties = MassModel::union_;
    Vec3 position{}, axis{0, 0, 1}, velocity{}, angular_velocity{};
    /// `velocity` was given (lab frame, as the outputs write it); without it a body in a sheared
    /// box starts on the shear profile.
    bool velocity_given = false;
    bool fixed = false;
    int line = 0;

    /// The rigid shape this spec describes: the one factory for the solver, the sources and
    /// their overlap tests.
    RodShape shape() const {
        if (model == RodModel::spherocylinder) return RodShape{1, diameter, diameter, length};
        return RodShape{spheres, diameter, spheres > 1 ? spacing : diameter, 0.0};
    }
};

/// A wall is an infinite plane (a line in 2D) or a finite convex facet: a polygon in 3D, a
/// segment in 2D (Space<Dim>::facet_kind names it); a mesh (3D) is a set of triangle facets.
enum class WallKind { plane, facet };

struct WallSpec {
    WallKind type = WallKind::plane;
    Vec3 point{}, normal{};
    std::vector<Vec3> vertices;
    int material = 0;
    double remove_at = std::numeric_limits<double>::infinity();  ///< [s]
    int line = 0;
    /// Prescribed motion (motion.hpp): translation [m/s], angular velocity [rad/s] (2D: the
    /// z component), the centre it turns about [m], a sinusoidal oscillation's amplitude [m] and
    /// frequency [Hz].
    Vec3 velocity{}, angular_velocity{}, center{}, oscillation_amplitude{};
    double oscillation_frequency = 0.0;
    bool moves() const {
        auto nz = [](const Vec3& v) { return v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0; };
        return nz(velocity) || nz(angular_velocity) || (nz(oscillation_amplitude) && oscillation_frequency > 0.0);
    }
    /// A mesh: the file (as written in the scene), and its triangles after scale and offset
    /// (`vertices` then holds the mesh's vertices, `triangles` their indices).
    std::string file;
    double scale = 1.0;
    Vec3 offset{};
    std::vector<std::array<int, 3>> triangles;
    bool is_mesh() const { return !file.empty(); }
};

struct SimulationSpec {
    int dimension = 3;
    double duration = 0.0;          ///< [s]
    double time_step = 0.0;         ///< dt [s]; 0 = automatic
    double steps_per_contact = 50;  ///< automatic dt = shortest contact time / this
    /// Largest overlap at the start, a fraction of the smaller diameter (a scene holding a
    /// compressed state has its contacts' overlaps; the guard stops at 0.1).
    double start_overlap = 0.02;
    Vec3 gravity{};                 ///< [m/s^2]
    double thickness = 0.0;         ///< 2D disk thickness [m]; 0 = each rod's own diameter
    double skin = -1.0;             ///< neighbour-list skin [m]; negative = 0.2 d_min
    double skin_growth = 16.0;      ///< a fast, uncrowded body's skin may grow to this many skins (>= 1; 1 = one skin for all)
    double impact_velocity = 0.0;   ///< speed for Hertz contact times [m/s]; 0 = estimated from the scene
    int line_time_step = 0;
    int line = 0, line_duration = 0, line_steps_per_contact = 0;  ///< of the table and keys, for messages
    /// Rods whose centre falls below this vertical coordinate (y in 2D, z in 3D) are removed and
    /// counted as discharged [m]; -inf = no sink.
    double sink = -std::numeric_limits<double>::infinity();
    /// Size factor (CLI --scale): multiplies every source's rate and stretches walls, source
    /// regions, the sink and the outlet height about the origin by scale^(1/dimension).
    double scale = 1.0;
    /// Periodic axes of the box [box_min, box_max) [m]; bodies' centres are kept inside it.
    std::array<bool, 3> periodic{};
    Vec3 box_min{}, box_max{};
    /// Lees-Edwards simple shear: gamma_dot [1/s], flow along x, gradient along the vertical.
    bool shear = false;
    double shear_rate = 0.0;
    /// x displacement of the image one box up at t = 0 [m]: a scene that continues a sheared
    /// state (summary.json's `shear_offset`) keeps the contacts across the sheared faces.
    double shear_offset = 0.0;
    /// Constant pressure [Pa] by a control of the box height (with shear) or of every box length
    /// (without: isotropic) (0: constant volume), and the control's time [s] (0: 20 d sqrt(rho / p)
    /// of the thinnest rod).
    double pressure = 0.0, pressure_time = 0.0;
    /// Without shear (every axis periodic): each box length by its own normal stress, not the
    /// mean pressure (`pressure_axes = "each"`).
    bool pressure_each_axis = false;
    int line_periodic = 0, line_box_min = 0, line_box_max = 0, line_shear_rate = 0, line_pressure = 0;
    bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
};

/// A `[[source]]`: pours rods of one shape ("layering") into a box at a given rate during
/// [start, stop), at uniformly random centres and orientations, never overlapping anything.
struct SourceSpec {
    RodSpec rod;                ///< geometry, material, velocity; position unused
    double rate = 0.0;          ///< [rods/s]
    double start = 0.0, stop = 0.0;  ///< [s]
    Vec3 region_min{}, region_max{};  ///< box of the rod centres [m]
    std::uint64_t seed = 1;
    Vec3 axis{0, 0, 1};         ///< preferred axis (with max_angle)
    double max_angle = 90.0;    ///< [deg] largest angle of the rod's axis line to `axis`; 90 = isotropic
    double gap = 0.0;           ///< clearance required at insertion [m]; default 0.05 d
    int max_tries = 20;         ///< random candidates per rod per attempt before it is deferred
    int line = 0;

    /// Rods this source pours in total.
    long total() const { return static_cast<long>(std::llround((stop - start) * rate)); }
};

struct OutputSpec {
    std::string directory = "out";
    int every = 0;  ///< steps between rows of bodies.csv; 0 = none
    double vtk_every = 0.0;         ///< [s] between ParaView frames (vtk/*.vtp + rods.pvd); 0 = none
    double checkpoint_every = 0.0;  ///< [s] between checkpoints in checkpoints/; 0 = none
    double stats_every = 0.0;       ///< [s] between rows of discharge.csv and orientation.csv; 0 = none
    std::vector<double> snapshots;  ///< [s] times of the rod snapshots (snapshots/*.csv, drawn as PNG)
    /// Rods above this vertical coordinate count as in the hopper [m]; -inf = the sink height.
    double outlet_height = -std::numeric_limits<double>::infinity();
    int stress_every = 0;  ///< steps between rows of stress.csv (periodic boxes); 0 = none
    int line_stress_every = 0;
    int wall_forces_every = 0;    ///< steps between rows of wall_forces.csv; 0 = none
    bool contact_forces = false;  ///< contacts in the VTK frames and contacts.csv
    int line = 0, line_every = 0, line_vtk_every = 0, line_checkpoint_every = 0, line_stats_every = 0;  ///< for messages
};

struct Scene {
    std::string path;  ///< the file it came from, for messages
    SimulationSpec simulation;
    OutputSpec output;
    std::vector<MaterialSpec> materials;
    std::vector<RodSpec> rods;
    std::vector<WallSpec> walls;
    std::vector<SourceSpec> sources;
    bool allow_unstable = false;  ///< accept a user time step above the stability limit
    /// Rods that will be added during the run (by sources): they count for the automatic time
    /// step, the stability limit and the neighbour skin as if present from the start.
    std::vector<RodSpec> expected_rods;

    /// `file:line: key: problem` as a SceneError.
    [[noreturn]] void fail(int line, const std::string& key, const std::string& problem) const {
        throw SceneError(path + ":" + std::to_string(line) + ": " + key + ": " + problem);
    }
};

}  // namespace rodem
