// SPDX-License-Identifier: MIT
// Lees-Edwards shear: an elastic, frictionless gas heated by the sheared boundaries (the work
// -sigma_xz gamma_dot V it does equals the gain of fluctuating plus elastic energy; the
// frictionless contact stress is symmetric; the momentum relative to the shear profile is
// conserved across the boundary), a sphere crossing the boundary (velocity jump, unwrapped
// path), restart bit for bit (with the pressure control's box height), 1 vs 2 threads.
#include <fmt/format.h>
#include <omp.h>

#include <boost/test/unit_test.hpp>
#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "helpers.hpp"
#include "rodem/run/run.hpp"
#include "rodem/stress.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
constexpr double L = 10e-3;  // box side [m]
constexpr double d = 1e-3;   // sphere diameter [m]

std::string vec_exact(int dim, double x, double y, double z) {
    return dim == 3 ? fmt::format("[{:.17g}, {:.17g}, {:.17g}]", x, y, z) : fmt::format("[{:.17g}, {:.17g}]", x, z);
}

std::string box_keys(int dim, double shear_rate, const std::string& extra = "") {
    const std::string p = dim == 3 ? "[true, true, true]" : "[true, true]";
    return fmt::format("periodic = {}\nbox_min = {}\nbox_max = {}\nshear_rate = {:.17g}\n{}", p,
                       vec_exact(dim, 0, 0, 0), vec_exact(dim, L, L, L), shear_rate, extra);
}

/// n^dim spheres on a lattice (2D: the y coordinate of vec_exact is unused), velocities relative
/// to the shear profile of +-v0 in pairs: zero total peculiar momentum exactly. The scene's
/// velocities are lab-frame: the profile is added here.
std::string gas(int dim, int n, double shear_rate, double e, double friction, const std::string& sim_extra = "",
                const std::string& shape = "model = \"sphere\"") {
    std::string t = simulation(dim, 1.0, box_keys(dim, shear_rate, sim_extra)) +
                    "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 200.0\n" +
                    fmt::format("restitution = {}\nfriction = {}\n", e, friction);
    const double h = L / n;
    const int total = dim == 3 ? n * n * n : n * n;
    unsigned state = 12345;
    auto uniform = [&] {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / 16777216.0 - 0.5;
    };
    std::vector<std::array<double, 3>> v(total);
    for (int k = 0; k < total / 2; ++k) {
        v[k] = {0.2 * uniform(), 0.2 * uniform(), 0.2 * uniform()};
        v[total - 1 - k] = {-v[k][0], -v[k][1], -v[k][2]};
    }
    for (int k = 0; k < total; ++k) {
        const int i = k % n, j = (k / n) % n, l = dim == 3 ? k / (n * n) : j;
        const double x = (i + 0.5) * h, y = dim == 3 ? (j + 0.5) * h : 0.0, z = (l + 0.5) * h;
        t += "[[rod]]\nmaterial = \"m\"\n" + shape + "\ndiameter = 1e-3\naxis = " + vec_exact(dim, 1.0, 0.0, 0.0) +
             "\nposition = " + vec_exact(dim, x, y, z) + "\nvelocity = " +
             vec_exact(dim, v[k][0] + shear_rate * (z - 0.5 * L), v[k][1], v[k][2]) + "\n";
    }
    return t;
}

/// Momentum relative to the shear profile, and its scale sum m |v'|.
template <int D>
std::pair<typename Space<D>::Vec, double> peculiar_momentum(const Solver<D>& s) {
    typename Space<D>::Vec p = Space<D>::Vec::Zero();
    double scale = 0.0;
    const auto& B = s.bodies();
    for (int b : B.mobile) {
        auto v = B.v[b];
        v[0] -= s.periodic().profile(B.x[b][D - 1]);
        p += B.mass[b] * v, scale += B.mass[b] * v.norm();
    }
    return {p, scale};
}

/// Fluctuating kinetic energy plus the springs' energy (every sphere pair, nearest image).
template <int D>
double fluctuating_energy(const Solver<D>& s, double k) {
    const auto& B = s.bodies();
    double e = 0.0;
    for (int b : B.mobile) {
        auto v = B.v[b];
        v[0] -= s.periodic().profile(B.x[b][D - 1]);
        e += 0.5 * B.mass[b] * v.squaredNorm() + 0.5 * Space<D>::dot(B.w[b], B.l[b]);
    }
    for (int i = 0; i < B.n_spheres(); ++i)
        for (int j = i + 1; j < B.n_spheres(); ++j) {
            if (B.sphere_body[i] == B.sphere_body[j]) continue;
            const double delta = d - s.periodic().min_image_of(B.sphere_x[j] - B.sphere_x[i]).norm();
            if (delta > 0.0) e += 0.5 * k * delta * delta;
        }
    return e;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(shear)

BOOST_AUTO_TEST_CASE_TEMPLATE(elastic_gas_heating_matches_boundary_work, T, Dims) {
    constexpr int D = T::value;
    const double gamma = 60.0;  // [1/s]: gamma L = 0.6 m/s across the box, thermal speeds ~0.1 m/s
    auto s = make_solver<D>(gas(D, 5, gamma, 1.0, 0.0));
    s.virial_every = 1;
    const double k = 200.0;
    const double e0 = fluctuating_energy(s, k);
    const auto [p0, scale] = peculiar_momentum(s);
    double work = 0.0, power_prev = -gamma * box_stress(s).total()(0, D - 1) * box_volume(s.periodic(), d);
    double asym = 0.0, size = 0.0;
    int crossings = 0;
    while (s.time() < 0.03) {
        s.step();
        const auto st = box_stress(s);
        const double power = -gamma * st.total()(0, D - 1) * box_volume(s.periodic(), d);
        work += 0.5 * s.dt() * (power + power_prev);
        power_prev = power;
        const auto& w = s.pair_virial();
        asym = std::max(asym, (w - w.transpose()).cwiseAbs().maxCoeff());
        size = std::max(size, w.cwiseAbs().maxCoeff());
    }
    for (const auto& c : s.unwrap_shift()) crossings += c[D - 1] != 0.0;
    BOOST_TEST_MESSAGE(D << "D: work " << work << " J, energy gain " << fluctuating_energy(s, k) - e0 << " J, "
                         << crossings << " bodies crossed the sheared faces");
    BOOST_TEST(crossings > 3);
    BOOST_TEST(work > 0.5 * e0);  // a strong heating, so the balance below means something
    BOOST_TEST(fluctuating_energy(s, k) - e0 == work, boost::test_tools::tolerance(0.01));
    BOOST_TEST(size > 0.0);
    BOOST_TEST(asym <= 1e-12 * size);
    const auto [p1, scale1] = peculiar_momentum(s);
    BOOST_TEST((p1 - p0).norm() <= 1e-12 * std::max(scale, scale1));
}

// The same balance for elastic, frictionless rods of three spheres (they spin: the rotational
// energy counts), 27 (9 in 2D) in the box: contacts between rods across the sheared faces.
BOOST_AUTO_TEST_CASE_TEMPLATE(elastic_rods_heating_matches_boundary_work, T, Dims) {
    constexpr int D = T::value;
    const double gamma = 60.0;
    auto s = make_solver<D>(gas(D, 3, gamma, 1.0, 0.0, "", "model = \"bumpy\"\nspheres = 3\nspacing = 1e-3"));
    s.virial_every = 1;
    const double k = 200.0, e0 = fluctuating_energy(s, k);
    double work = 0.0, power_prev = -gamma * box_stress(s).total()(0, D - 1) * box_volume(s.periodic(), d);
    int crossings = 0;
    while (s.time() < 0.1) {
        s.step();
        const double power = -gamma * box_stress(s).total()(0, D - 1) * box_volume(s.periodic(), d);
        work += 0.5 * s.dt() * (power + power_prev);
        power_prev = power;
    }
    for (const auto& c : s.unwrap_shift()) crossings += c[D - 1] != 0.0;
    BOOST_TEST_MESSAGE(D << "D rods: work " << work << " J, energy gain " << fluctuating_energy(s, k) - e0 << " J, "
                         << crossings << " rods crossed the sheared faces");
    int across = 0;  // pairs listed across the sheared faces now
    for (const auto& p : s.neighbors().pairs) across += s.neighbors().crosses(p.image);
    BOOST_TEST(across > 0);
    if (D == 3) BOOST_TEST(crossings > 0);
    BOOST_TEST(work > 0.5 * e0);
    BOOST_TEST(fluctuating_energy(s, k) - e0 == work, boost::test_tools::tolerance(0.01));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(sphere_crossing_the_sheared_face, T, Dims) {
    constexpr int D = T::value;
    const double gamma = 10.0;
    std::string t = simulation(D, 1.0, box_keys(D, gamma)) + material("", 1.0) +
                    "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = " +
                    vec_exact(D, 5e-3, 5e-3, 9.5e-3) + "\nvelocity = " + vec_exact(D, 0.01, 0.0, 1.0) + "\n" +
                    "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nfixed = true\nposition = " +
                    vec_exact(D, 1e-3, 1e-3, 5e-3) + "\n";
    auto s = make_solver<D>(t);
    const int b = s.bodies().id[0] == 0 ? 0 : 1;
    const double vx0 = s.bodies().v[b][0];
    BOOST_TEST(vx0 == 0.01);  // (lab-frame: the scene's velocity as it is)
    while (s.time() < 2e-3) s.step();  // crosses z = 10 mm at t = 0.5 ms
    const auto& x = s.bodies().x[b];
    BOOST_TEST(s.unwrap_shift()[b][D - 1] == 1.0);
    BOOST_TEST(s.bodies().v[b][0] == vx0 - gamma * L, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(x[D - 1] < 2e-3);
    // Unwrapped, it moved on a straight line at its starting velocity.
    const auto u = s.periodic().unwrapped(x, s.unwrap_shift()[b]);
    BOOST_TEST(u[D - 1] == 9.5e-3 + 1.0 * s.time(), boost::test_tools::tolerance(1e-9));
    BOOST_TEST(u[0] == 5e-3 + vx0 * s.time(), boost::test_tools::tolerance(1e-9));
    // Wrapped, it is where the image offset put it.
    const double offset_total = gamma * L * s.time();
    double expect_x = 5e-3 + vx0 * s.time() - offset_total;
    expect_x -= L * std::floor(expect_x / L);
    BOOST_TEST(x[0] == expect_x, boost::test_tools::tolerance(1e-9));
}

namespace {
/// Frictional bumpy rods at constant pressure: the control moves the box height.
template <int D>
std::string rod_box(double restitution = 0.5, double friction = 0.5) {
    std::string t = simulation(D, 1.0, box_keys(D, 20.0, "pressure = 5.0\npressure_time = 2e-3\nsteps_per_contact = 25")) +
                    fmt::format("[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 200.0\nrestitution = {}\n"
                                "friction = {}\n", restitution, friction);
    // Rods of 3 d along x, three to a row (3.3 mm apart), rows 1.2 mm apart (2D), 2 x 4 rows (3D).
    for (int k = 0; k < 24; ++k) {
        const int row = D == 3 ? k / 6 : k / 3;
        const double x = 1.7e-3 + 3.3e-3 * (k % 3), z = 0.7e-3 + (D == 3 ? 2.4e-3 : 1.2e-3) * row;
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"bumpy\"\ndiameter = 1e-3\nspheres = 3\nspacing = 1e-3\nposition = " +
             vec_exact(D, x, D == 3 ? 2.5e-3 + 5e-3 * ((k / 3) % 2) : 0.0, z) + "\naxis = " +
             vec_exact(D, 1.0, 0.05, 0.05 * (k % 3)) + "\n";
    }
    return t;
}
}  // namespace

BOOST_AUTO_TEST_CASE_TEMPLATE(restart_is_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    auto a = make_solver<D>(rod_box<D>());
    for (int n = 0; n < 3000; ++n) a.step();
    const std::string mid = a.save_state();
    for (int n = 0; n < 3000; ++n) a.step();
    auto b = make_solver<D>(rod_box<D>());
    b.load_state(mid);
    for (int n = 0; n < 3000; ++n) b.step();
    BOOST_TEST(a.periodic().hi[D - 1] != L);  // the pressure control moved the box
    BOOST_TEST(a.neighbors().n_builds > 5);
    BOOST_TEST((a.save_state() == b.save_state()));
}

namespace {
template <int D>
std::string components(const typename Space<D>::Vec& v) {
    std::string s;
    for (int a = 0; a < D; ++a) s += fmt::format("{}{:.17g}", a ? ", " : "", v[a]);
    return "[" + s + "]";
}

/// A scene holding a's state as it is: its box, the image offset (or `offset`), and each rod's
/// centre, axis, velocity (lab-frame, as the outputs write it) and angular velocity.
template <int D>
std::string continuation(const Solver<D>& a, double offset, double restitution, double friction) {
    const auto& per = a.periodic();
    std::string t = simulation(D, 1.0,
                               fmt::format("periodic = {}\nbox_min = {}\nbox_max = {}\nshear_rate = 20.0\n"
                                           "shear_offset = {:.17g}\npressure = 5.0\npressure_time = 2e-3\n"
                                           "steps_per_contact = 25\n",
                                           D == 3 ? "[true, true, true]" : "[true, true]", components<D>(per.lo),
                                           components<D>(per.hi), offset)) +
                    fmt::format("[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 200.0\nrestitution = {}\n"
                                "friction = {}\n", restitution, friction);
    const auto& B = a.bodies();
    for (int i : B.by_id()) {
        auto x = B.x[i], v = B.v[i], count = Space<D>::Vec::Zero().eval();
        per.wrap_body(x, v, count);
        const Eigen::Vector3d w = Space<D>::angvel_xyz(B.w[i]);
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"bumpy\"\ndiameter = 1e-3\nspheres = 3\nspacing = 1e-3\nposition = " +
             components<D>(x) + "\naxis = " + components<D>(B.axis(i)) + "\nvelocity = " + components<D>(v) +
             "\nangular_velocity = " +
             (D == 3 ? fmt::format("[{:.17g}, {:.17g}, {:.17g}]", w[0], w[1], w[2]) : fmt::format("{:.17g}", w[2])) + "\n";
    }
    return t;
}
}  // namespace

BOOST_AUTO_TEST_CASE_TEMPLATE(a_scene_continues_a_sheared_state, T, Dims) {
    // Elastic, frictionless rods: the forces are a function of the positions alone, so a scene
    // written from a sheared state, with summary.json's box and image offset, has the forces the
    // state had; without the offset the contacts across the sheared faces are other ones.
    constexpr int D = T::value;
    std::string text = rod_box<D>(1.0, 0.0);
    int k = 0;  // (rods moving up and down in turn, so that they meet, also across the faces)
    for (auto at = text.find("\naxis = "); at != std::string::npos;) {
        const std::string v = "\nvelocity = " + vec_exact(D, 0.0, 0.0, ++k % 2 ? 0.05 : -0.05);
        text.insert(at, v);
        at = text.find("\naxis = ", at + v.size() + 1);
    }
    auto a = make_solver<D>(text);
    // (the last step not one of the pressure control, whose affine move of the heights comes
    // after the force pass)
    auto touching = [](const Solver<D>& s) {  // two spheres in contact across the sheared faces
        const auto& B = s.bodies();
        const double half = 0.5 * s.periodic().length(D - 1);
        for (int i = 0; i < B.n_spheres(); ++i)
            for (int j = i + 1; j < B.n_spheres(); ++j)
                if (B.sphere_body[i] != B.sphere_body[j] && std::abs(B.sphere_x[j][D - 1] - B.sphere_x[i][D - 1]) > half &&
                    s.periodic().min_image_of(B.sphere_x[j] - B.sphere_x[i]).norm() < d)
                    return true;
        return false;
    };
    // (touching for some steps: a contact's first step integrates the force over the part of the
    // step in contact, from the velocities, which a scene does not hold at that stage of a step)
    int touched = 0;
    while (a.steps() < 200000 && !(touched >= 5 && a.steps() % a.pressure_every != 0)) {
        a.step();
        touched = touching(a) ? touched + 1 : 0;
    }
    BOOST_TEST(a.steps() % a.pressure_every != 0);
    const double offset = std::remainder(a.periodic().offset, L);
    BOOST_TEST(std::abs(offset) > 1e-4);
    auto b = make_solver<D>(continuation(a, offset, 1.0, 0.0));
    auto c = make_solver<D>(continuation(a, 0.0, 1.0, 0.0));
    BOOST_TEST(b.periodic().offset == offset);
    double scale = 0.0, off_b = 0.0, off_c = 0.0;
    const auto ia = a.bodies().by_id(), ib = b.bodies().by_id(), ic = c.bodies().by_id();
    for (std::size_t q = 0; q < ia.size(); ++q) {
        const auto fa = a.bodies().force[ia[q]];
        scale = std::max(scale, fa.norm());
        off_b = std::max(off_b, (b.bodies().force[ib[q]] - fa).norm());
        off_c = std::max(off_c, (c.bodies().force[ic[q]] - fa).norm());
    }
    BOOST_TEST(scale > 0.0);
    BOOST_TEST(off_b <= 1e-6 * scale);
    BOOST_TEST(off_c > 1e-2 * scale);  // (the test would not show the offset matters otherwise)
}

BOOST_AUTO_TEST_CASE_TEMPLATE(one_and_two_threads_agree, T, Dims) {
    constexpr int D = T::value;
    auto run = [](int threads) {
        omp_set_num_threads(threads);
        auto s = make_solver<D>(rod_box<D>());
        s.parallel_threshold = 0;
        s.block_contacts = 16;
        for (int n = 0; n < 2000; ++n) s.step();
        omp_set_num_threads(2);
        return s.save_state();
    };
    BOOST_TEST((run(1) == run(2)));
}

BOOST_AUTO_TEST_CASE(scene_errors_name_the_key_and_line) {
    auto error_of = [](const std::string& text) -> std::string {
        try {
            load_scene_from_string(text, "s.toml");
        } catch (const SceneError& e) {
            return e.what();
        }
        return "";
    };
    const std::string mat = material("", 1.0);
    auto sphere = [](double x) {
        return fmt::format("[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\nposition = [{}, 5e-3, 5e-3]\n", x);
    };
    auto sim = [](const std::string& keys) { return "[simulation]\ndimension = 3\nduration = 0.1\n" + keys + "\n"; };
    const std::string box = "periodic = [true, true, true]\nbox_min = [0.0, 0.0, 0.0]\n";
    // line 6: box_max; a box shorter than 2 x (rod + skin) along x
    BOOST_TEST(error_of(sim(box + "box_max = [2e-3, 10e-3, 10e-3]") + mat + sphere(1e-3)).find(
                   "s.toml:6: simulation.box_max: the periodic length along x") == 0u);
    BOOST_TEST(error_of(sim(box + "box_max = [10e-3, 10e-3, 10e-3]") + mat + sphere(12e-3)).find(
                   "rod[0].position: x = 0.012 m is outside the periodic box") != std::string::npos);
    BOOST_TEST(error_of(sim("periodic = [true, true, false]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [1e-2, 1e-2, 1e-2]\n"
                            "shear_rate = 1.0") + mat + sphere(1e-3))
                   .find("s.toml:7: simulation.shear_rate: needs periodic x and z axes") == 0u);
    BOOST_TEST(error_of(sim("box_min = [0.0, 0.0, 0.0]") + mat + sphere(1e-3))
                   .find("s.toml:4: simulation.box_min: only with a periodic axis") == 0u);
    BOOST_TEST(error_of(sim("periodic = [true, true, false]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [1e-2, 1e-2, 1e-2]\n"
                            "pressure = 5.0") + mat + sphere(1e-3))
                   .find("s.toml:7: simulation.pressure: only with shear_rate") == 0u);
    BOOST_TEST(error_of(sim(box + "box_max = [1e-2, 1e-2, 1e-2]\npressure = 5.0") + mat + sphere(1e-3)) == "");
    BOOST_TEST(error_of(sim(box + "box_max = [1e-2, 1e-2, 1e-2]\nshear_rate = 1.0\npressure = 5.0\npressure_axes = \"each\"") +
                        mat + sphere(1e-3))
                   .find("s.toml:9: simulation.pressure_axes: only with pressure and without shear_rate") == 0u);
    BOOST_TEST(error_of(sim(box + "box_max = [1e-2, 1e-2, 1e-2]\npressure = 5.0\npressure_axes = \"x\"") + mat + sphere(1e-3))
                   .find("s.toml:8: simulation.pressure_axes: \"x\" is not one of") == 0u);
    BOOST_TEST(error_of(sim(box + "box_max = [1e-2, 1e-2, 1e-2]\nshear_offset = 1e-3") + mat + sphere(1e-3))
                   .find("s.toml:7: simulation.shear_offset: only with shear_rate") == 0u);
    BOOST_TEST(error_of(sim("") + "[output]\nstress_every = 10\n" + mat + sphere(1e-3))
                   .find("s.toml:6: output.stress_every: needs a periodic box") == 0u);
    BOOST_TEST(error_of(sim(box + "box_max = [1e-2, 1e-2, 1e-2]\nshear_rate = 1.0") + mat + sphere(1e-3)) == "");
}

BOOST_AUTO_TEST_CASE_TEMPLATE(run_writes_stress_and_unwrapped_centres, T, Dims) {
    // The command line's outputs of a sheared box: stress.csv with its columns and a row every
    // stress_every steps, bodies.csv with the unwrapped centres, and a restart that continues
    // both byte for byte.
    constexpr int D = T::value;
    std::string text = gas(D, 3, 20.0, 0.9, 0.3);
    const auto at = text.find("duration = ");
    text.replace(at, text.find('\n', at) - at, "duration = 0.02");
    text += "[output]\nstress_every = 50\nevery = 100\ncheckpoint_every = 0.01\n";
    const Scene scene = load_scene_from_string(text, "s.toml");
    const auto a = std::filesystem::temp_directory_path() / ("rodem_shear_run_a_" + std::to_string(D));
    const auto b = std::filesystem::temp_directory_path() / ("rodem_shear_run_b_" + std::to_string(D));
    std::filesystem::remove_all(a), std::filesystem::remove_all(b);
    const RunReport rep = run(scene, {a.string(), true, ""});
    const std::string stress = slurp(a / "stress.csv");
    BOOST_TEST(stress.rfind("t,sxx,syy,szz,sxy,sxz,syz,pressure,mu,I,packing_fraction\n", 0) == 0u);
    const long rows = std::count(stress.begin(), stress.end(), '\n') - 1;
    BOOST_TEST(rows == rep.steps / 50 + 1);  // step 0 included
    const std::string bodies = slurp(a / "bodies.csv");
    BOOST_TEST(bodies.substr(0, bodies.find('\n')).find(",xu,yu,zu") != std::string::npos);
    std::vector<std::filesystem::path> cks;
    for (const auto& e : std::filesystem::directory_iterator(a / "checkpoints")) cks.push_back(e.path());
    std::sort(cks.begin(), cks.end());
    BOOST_REQUIRE(!cks.empty());
    run(scene, {b.string(), true, cks.front().string()});
    for (const char* f : {"stress.csv", "bodies.csv", "final_state.csv"}) BOOST_TEST(slurp(a / f) == slurp(b / f), f);
    // The box keys made the checkpoint's state: a restart at another shear rate is refused.
    const Scene faster = load_scene_from_string(text, "s.toml", {"simulation.shear_rate=40.0"});
    std::string refused;
    try {
        run(faster, {b.string(), true, cks.front().string()});
    } catch (const std::exception& e) {
        refused = e.what();
    }
    BOOST_TEST(refused.find("simulation.shear_rate (checkpoint: 20, scene: 40)") != std::string::npos, refused);
}

namespace {
/// The rows of a CSV file with a header, by column name.
std::vector<std::map<std::string, double>> read_csv(const std::filesystem::path& p) {
    std::istringstream in(slurp(p));
    std::string line;
    std::vector<std::string> names;
    std::getline(in, line);
    for (std::istringstream h(line); std::getline(h, line, ',');) names.push_back(line);
    std::vector<std::map<std::string, double>> rows;
    while (std::getline(in, line)) {
        std::istringstream r(line);
        std::map<std::string, double> row;
        std::string cell;
        for (std::size_t k = 0; k < names.size() && std::getline(r, cell, ','); ++k) row[names[k]] = std::stod(cell);
        rows.push_back(std::move(row));
    }
    return rows;
}

/// The number after `"key": ` in a JSON text.
double json_number(const std::string& text, const std::string& key) {
    const auto at = text.find("\"" + key + "\": ");
    BOOST_REQUIRE(at != std::string::npos);
    return std::stod(text.substr(at + key.size() + 4));
}

/// The scene a user writes to continue a run: the scene's [simulation] and material with the
/// image offset of summary.json, and final_state.csv's rows as [[rod]] entries (spheres).
std::string continued_from_outputs(int dim, double gamma, const std::filesystem::path& out) {
    const double offset = json_number(slurp(out / "summary.json"), "shear_offset");
    std::string t = simulation(dim, 1.0, box_keys(dim, gamma, fmt::format("shear_offset = {:.17g}\n", offset))) +
                    "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 200.0\nrestitution = 1\nfriction = 0\n";
    for (const auto& r : read_csv(out / "final_state.csv"))
        t += "[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = 1e-3\naxis = " + vec_exact(dim, 1.0, 0.0, 0.0) +
             "\nposition = " + vec_exact(dim, r.at("x"), r.at("y"), dim == 3 ? r.at("z") : r.at("y")) +
             "\nvelocity = " + vec_exact(dim, r.at("vx"), r.at("vy"), dim == 3 ? r.at("vz") : r.at("vy")) + "\n";
    return t;
}

/// Least-squares slope of the bodies' x velocity over their height [1/s].
template <int D>
double measured_shear_rate(const Solver<D>& s) {
    const auto& B = s.bodies();
    double n = 0.0, z = 0.0, v = 0.0, zz = 0.0, zv = 0.0;
    for (int b : B.mobile) {
        const double h = B.x[b][D - 1], u = B.v[b][0];
        n += 1.0, z += h, v += u, zz += h * h, zv += h * u;
    }
    return (zv - z * v / n) / (zz - z * z / n);
}
}  // namespace

// Velocities in a scene are lab-frame, as the outputs write them: a sheared run written out
// (final_state.csv and summary.json's image offset), turned into [[rod]] entries and run on
// continues the uninterrupted run. Elastic, frictionless spheres: the forces depend on the
// positions alone, so only round-off (sums in another order, the reduced offset) separates them.
BOOST_AUTO_TEST_CASE_TEMPLATE(final_state_round_trip_continues_the_flow, T, Dims) {
    constexpr int D = T::value;
    const double gamma = 60.0;
    std::string text = gas(D, 5, gamma, 1.0, 0.0);
    const auto at = text.find("duration = ");
    text.replace(at, text.find('\n', at) - at, "duration = 0.01");
    const auto out = std::filesystem::temp_directory_path() / ("rodem_shear_round_trip_" + std::to_string(D));
    std::filesystem::remove_all(out);
    const RunReport first = run(load_scene_from_string(text, "s.toml"), {out.string(), true, ""});
    auto a = make_solver<D>(text);  // the uninterrupted run
    while (a.steps() < first.steps) a.step();
    auto c = make_solver<D>(continued_from_outputs(D, gamma, out));
    BOOST_TEST(c.dt() == a.dt());
    const long more = 2000;
    for (long n = 0; n < more; ++n) a.step(), c.step();
    double dx = 0.0, dv = 0.0, v_scale = 0.0;
    int crossed = 0;
    const auto ia = a.bodies().by_id(), ic = c.bodies().by_id();
    for (std::size_t k = 0; k < ia.size(); ++k) {
        auto xa = a.bodies().x[ia[k]], va = a.bodies().v[ia[k]], xc = c.bodies().x[ic[k]], vc = c.bodies().v[ic[k]];
        auto count = Space<D>::Vec::Zero().eval();
        a.periodic().wrap_body(xa, va, count), c.periodic().wrap_body(xc, vc, count);
        // (the two boxes' offsets may differ by whole box lengths along x: the same images)
        dx = std::max(dx, a.periodic().min_image_of(xc - xa).norm());
        dv = std::max(dv, (vc - va).norm());
        v_scale = std::max(v_scale, va.norm());
        crossed += c.unwrap_shift()[ic[k]][D - 1] != 0.0;
    }
    BOOST_TEST_MESSAGE(D << "D round trip: position difference " << dx / d << " d, velocity " << dv / v_scale
                         << " of the fastest, " << crossed << " spheres crossed the sheared faces after the restart");
    BOOST_TEST(crossed > 0);
    BOOST_TEST(c.n_active_contacts() > 0);
    BOOST_TEST(dx <= 1e-9 * d);
    BOOST_TEST(dv <= 1e-9 * v_scale);
}

// Rods given the lab-frame profile (as `velocity ramp` gives it) start exactly as rods given no
// velocity, and shear at the imposed rate; a rod given a zero velocity starts at rest.
BOOST_AUTO_TEST_CASE_TEMPLATE(rods_given_the_lab_profile_shear_at_the_imposed_rate, T, Dims) {
    constexpr int D = T::value;
    const double gamma = 20.0;  // (rod_box's)
    const std::string plain = rod_box<D>();
    std::string ramp = plain, still = plain;
    for (std::size_t at = ramp.find("\nposition = "); at != std::string::npos; at = ramp.find("\nposition = ", at + 1)) {
        const std::size_t open = at + 13, close = ramp.find(']', open);
        std::vector<double> x;
        for (std::istringstream in(ramp.substr(open, close - open)); in;) {
            double c = 0.0;
            char comma = 0;
            if (in >> c) x.push_back(c);
            in >> comma;
        }
        const std::string v = "\nvelocity = " + vec_exact(D, gamma * (x.back() - 0.5 * (0.0 + L)), 0.0, 0.0);
        ramp.insert(close + 1, v);
    }
    still.insert(still.find("\naxis = "), "\nvelocity = " + vec_exact(D, 0.0, 0.0, 0.0));
    auto a = make_solver<D>(plain), b = make_solver<D>(ramp), c = make_solver<D>(still);
    BOOST_TEST(measured_shear_rate(a) == gamma, boost::test_tools::tolerance(1e-9));
    BOOST_TEST((a.save_state() == b.save_state()));
    const int first = c.bodies().by_id()[0];
    BOOST_TEST(c.bodies().v[first].norm() == 0.0);
    BOOST_TEST(a.bodies().v[a.bodies().by_id()[0]][0] != 0.0);  // (the rod below mid-height moves)
    for (int n = 0; n < 2000; ++n) a.step(), b.step();
    BOOST_TEST((a.save_state() == b.save_state()));
    // At constant volume (the pressure control squeezes the heights, not the velocities) the
    // rods keep shearing at the imposed rate; with the profile added twice they would at 2 gamma.
    auto constant_volume = [](std::string t) {
        const std::string keys = "pressure = 5.0\npressure_time = 2e-3\n";
        return t.replace(t.find(keys), keys.size(), "");
    };
    auto e = make_solver<D>(constant_volume(ramp));
    BOOST_TEST(measured_shear_rate(e) == gamma, boost::test_tools::tolerance(1e-9));
    while (e.time() < 0.05) e.step();  // a strain of 1
    BOOST_TEST_MESSAGE(D << "D: measured shear rate " << measured_shear_rate(e) << " 1/s after a strain of 1");
    BOOST_TEST(measured_shear_rate(e) == gamma, boost::test_tools::tolerance(0.1));
}

BOOST_AUTO_TEST_SUITE_END()
