// SPDX-License-Identifier: MIT
// Moving walls against closed forms: a rod on a conveyor belt slides at mu g t until it rides at
// the belt's speed, the belt feeling mu M g meanwhile; a frictionless rotating paddle sends a
// resting sphere off at (1 + e) omega R along its normal. And the bits: a restart continues a
// moving wall's run exactly, and one or two threads give the same state.
#include <omp.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "helpers.hpp"
#include "rodem/io/wall_forces_csv.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {

constexpr double g = 9.81, mu = 0.4, belt = 0.05;
constexpr double d = 1e-3;

/// A rod of 5 spheres lying along x on a belt (the floor moving at `belt` along x).
template <int D>
Solver<D> belt_scene() {
    const std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0.0, -g)) + material("friction = " + std::to_string(mu) + "\ntangential_damping_ratio = 1.0") +
                          "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = " + vec(D, 0, 0) + "\nnormal = " +
                          vec(D, 0, 1) + "\nvelocity = " + vec(D, belt, 0) + "\n" +
                          "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\nposition = " +
                          vec(D, 0.0, 0.5 * d) + "\naxis = " + vec(D, 1.0, 0.0) + "\n";
    return make_solver<D>(t);
}

/// The force on the walls [N] from the contacts the last pass recorded.
template <int D>
typename Solver<D>::Vec wall_force(const Solver<D>& s) {
    typename Solver<D>::Vec f = Solver<D>::Vec::Zero();
    for (const auto& c : s.recorded_contacts())
        if (c.body_j < 0) f += c.normal_force + c.tangential_force;
    return f;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(moving_walls)

BOOST_AUTO_TEST_CASE_TEMPLATE(rod_on_a_belt_slides_then_rides, T, Dims) {
    constexpr int D = T::value;
    auto s = belt_scene<D>();
    const double m = s.bodies().mass[0];
    // (It starts at rest, just touching: it settles within a few contact times.)
    const double t_slip = belt / (mu * g);  // ~ 12.7 ms
    s.record_contacts = true;
    double checked = 0.0;
    while (s.time() < 0.8 * t_slip) {
        s.step();
        if (s.time() > 0.3 * t_slip && checked < 1.0) {
            // Slipping: v = mu g t (from the first contact's spring, a contact time late),
            // and the belt is pulled back by mu M g.
            const double v = s.bodies().v[0][0];
            BOOST_TEST(v == mu * g * s.time(), boost::test_tools::tolerance(0.02));
            const auto f = wall_force<D>(s);
            BOOST_TEST(-f[0] == mu * m * g, boost::test_tools::tolerance(0.02));
            BOOST_TEST(-f[D - 1] == m * g, boost::test_tools::tolerance(0.02));
            checked = 1.0;
        }
    }
    BOOST_TEST(checked == 1.0);
    while (s.time() < 2.0 * t_slip) s.step();
    // Riding: at the belt's speed, and no pull on it.
    BOOST_TEST(s.bodies().v[0][0] == belt, boost::test_tools::tolerance(1e-3));
    BOOST_TEST(std::abs(wall_force<D>(s)[0]) < 1e-3 * mu * m * g);
    // The belt's geometry does not change as it moves in its own plane: the rod rests.
    BOOST_TEST(std::abs(s.bodies().v[0][D - 1]) < 1e-4);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(paddle_strikes_a_resting_sphere, T, Dims) {
    constexpr int D = T::value;
    const double e = 0.7, omega = 10.0, R = 0.01, r = 0.5 * d, gap = 0.1 * r;
    // The paddle: from the axis (z, through the origin) out to 2 R along x, in the x-z plane
    // (2D: a segment along x), turning towards +y; the sphere rests at (R, r + gap).
    std::string paddle = D == 3 ? "type = \"polygon\"\nvertices = [[0.0, 0.0, -0.002], [0.02, 0.0, -0.002], "
                                  "[0.02, 0.0, 0.002], [0.0, 0.0, 0.002]]\nangular_velocity = [0.0, 0.0, 10.0]\n"
                                : "type = \"segment\"\nvertices = [[0.0, 0.0], [0.02, 0.0]]\nangular_velocity = 10.0\n";
    const std::string pos = D == 3 ? "[0.01, " + std::to_string(r + gap) + ", 0.0]" : "[0.01, " + std::to_string(r + gap) + "]";
    const std::string text = simulation(D, 1.0) + material("", e) + "[[wall]]\nmaterial = \"m\"\n" + paddle +
                             "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = " + pos + "\n";
    auto s = make_solver<D>(text);
    // It touches at the angle theta where the sphere's distance to the paddle's line is r:
    // (r + gap) cos theta - R sin theta = r, at the paddle's point s_c = R cos + (r + gap) sin
    // from the axis, which moves at omega s_c along the normal (-sin, cos).
    double theta = 0.0;
    for (int k = 0; k < 50; ++k)
        theta -= ((r + gap) * std::cos(theta) - R * std::sin(theta) - r) / (-(r + gap) * std::sin(theta) - R * std::cos(theta));
    const double s_c = R * std::cos(theta) + (r + gap) * std::sin(theta);
    const double t_touch = theta / omega;
    while (s.time() < t_touch + 20e-5) s.step();
    const auto v = s.bodies().v[0];
    BOOST_TEST(v.norm() == (1.0 + e) * omega * s_c, boost::test_tools::tolerance(2e-3));
    // Along the paddle's normal at the impact.
    const double along = (-std::sin(theta) * v[0] + std::cos(theta) * v[1]) / v.norm();
    BOOST_TEST(along > 1.0 - 1e-4);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(pose_is_computed_from_the_time, T, Dims) {
    constexpr int D = T::value;
    // A segment/polygon turning about a centre off the origin, translating and shaking: its
    // vertices (what the VTK frames and walls.csv draw) are the closed form at every t.
    const double w = 3.0, c0 = 0.004, v = 0.02, amp = 1e-4, f = 40.0;
    std::string wall = D == 3 ? "type = \"polygon\"\nvertices = [[0.01, 0.0, -0.002], [0.02, 0.0, -0.002], "
                                "[0.02, 0.0, 0.002]]\nangular_velocity = [0.0, 0.0, 3.0]\ncenter = [0.004, 0.0, 0.0]\n"
                                "velocity = [0.0, 0.0, 0.02]\noscillation_amplitude = [0.0, 0.0, 1e-4]\n"
                              : "type = \"segment\"\nvertices = [[0.01, 0.0], [0.02, 0.0]]\nangular_velocity = 3.0\n"
                                "center = [0.004, 0.0]\nvelocity = [0.0, 0.02]\noscillation_amplitude = [0.0, 1e-4]\n";
    auto s = make_solver<D>(simulation(D, 1.0) + material() + "[[wall]]\nmaterial = \"m\"\n" + wall +
                            "oscillation_frequency = 40.0\n[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\n"
                            "position = " + vec(D, -0.05, 0.0) + "\n");
    for (int k = 0; k < 20000; ++k) s.step();
    const double t = s.time(), a = w * t;
    const double up = v * t + amp * std::sin(2.0 * std::numbers::pi * f * t);
    const auto& p = s.walls()[0].vertices[1];  // (0.02, 0) at t = 0: 0.016 from the centre
    BOOST_TEST(p[0] == c0 + 0.016 * std::cos(a), boost::test_tools::tolerance(1e-12));
    BOOST_TEST(p[1] == (D == 3 ? 0.016 * std::sin(a) : 0.016 * std::sin(a) + up), boost::test_tools::tolerance(1e-12));
    if constexpr (D == 3) BOOST_TEST(p[2] == -0.002 + up, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(a > 0.005);  // (it did turn)
}

/// A sphere and a rod in a turning, vibrated box of segments/polygons, with friction.
template <int D>
Solver<D> churn(const std::string& walls_extra) {
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0.0, -g)) + material("friction = 0.3");
    const double h = 3e-3;
    auto wall = [&](double x0, double z0, double x1, double z1) {
        if (D == 2)
            return "[[wall]]\ntype = \"segment\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", " +
                   std::to_string(z0) + "], [" + std::to_string(x1) + ", " + std::to_string(z1) + "]]\n" + walls_extra;
        return "[[wall]]\ntype = \"polygon\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", -0.003, " +
               std::to_string(z0) + "], [" + std::to_string(x1) + ", -0.003, " + std::to_string(z1) + "], [" +
               std::to_string(x1) + ", 0.003, " + std::to_string(z1) + "], [" + std::to_string(x0) + ", 0.003, " +
               std::to_string(z0) + "]]\n" + walls_extra;
    };
    t += wall(-h, -h, h, -h) + wall(h, -h, h, h) + wall(h, h, -h, h) + wall(-h, h, -h, -h);
    // Resting on the floor, side by side: the box's turn and shake push them at once.
    const double x[3] = {-2.0e-3, -0.5e-3, 1.4e-3};
    for (int k = 0; k < 3; ++k)
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = " + std::to_string(1 + k) +
             "\nspacing = 0.5e-3\nposition = " + vec(D, x[k], -h + 0.5e-3) + "\naxis = " + vec(D, 1.0, 0.0) + "\n";
    return make_solver<D>(t);
}

template <int D>
std::string turning_box() {
    return D == 3 ? "angular_velocity = [0.0, 20.0, 0.0]\noscillation_amplitude = [0.0, 0.0, 1e-4]\n"
                    "oscillation_frequency = 30.0\n"
                  : "angular_velocity = -20.0\noscillation_amplitude = [0.0, 1e-4]\noscillation_frequency = 30.0\n";
}

BOOST_AUTO_TEST_CASE_TEMPLATE(restart_with_moving_walls_is_bitwise, T, Dims) {
    constexpr int D = T::value;
    auto a = churn<D>(turning_box<D>());
    for (int k = 0; k < 3000; ++k) a.step();
    const std::string mid = a.save_state();
    for (int k = 0; k < 3000; ++k) a.step();
    auto b = churn<D>(turning_box<D>());
    b.load_state(mid);
    for (int k = 0; k < 3000; ++k) b.step();
    BOOST_TEST(a.save_state() == b.save_state());
    // The box did move the rods (sideways: not gravity).
    double moved = 0.0;
    for (int i = 0; i < a.bodies().n_bodies(); ++i) moved += std::abs(a.bodies().v[i][0]);
    BOOST_TEST(moved > 1e-3);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(moving_walls_same_bits_on_one_and_two_threads, T, Dims) {
    constexpr int D = T::value;
    std::string states[2];
    for (int threads = 1; threads <= 2; ++threads) {
        auto s = churn<D>(turning_box<D>());
        s.parallel_threshold = 0;
        s.block_contacts = 4;
        s.team.adaptive = false;
        omp_set_num_threads(threads);
        s.record_contacts = true;
        for (int k = 0; k < 3000; ++k) s.step();
        states[threads - 1] = s.save_state() + wall_force_rows(contacts_by_id(s), s.walls(), s.time(), 4);
    }
    omp_set_num_threads(2);
    BOOST_TEST(states[0] == states[1]);
}

BOOST_AUTO_TEST_CASE(run_writes_wall_forces_and_contacts) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / "rodem_moving_walls_run";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const double t_end = 0.6 * belt / (mu * g);
    const std::string scene = simulation(3, t_end, "gravity = [0.0, 0.0, -9.81]") +
                              "[output]\nwall_forces_every = 100\ncontact_forces = true\nvtk_every = 0.002\n" +
                              material("friction = " + std::to_string(mu)) +
                              "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n"
                              "velocity = [0.05, 0.0, 0.0]\ncenter = [0.0, 0.0, -0.01]\n"
                              "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 5\nspacing = 0.5e-3\n"
                              "position = [0.0, 0.0, 0.0005]\naxis = [1.0, 0.0, 0.0]\n";
    { std::ofstream(dir / "belt.toml") << scene; }
    const int status = std::system((std::string(RODEM_EXE) + " run " + (dir / "belt.toml").string() + " --out " +
                                    (dir / "out").string() + " --quiet > /dev/null 2>&1").c_str());
    BOOST_TEST_REQUIRE(status == 0);
    std::ifstream in(dir / "out" / "wall_forces.csv");
    std::string line;
    std::getline(in, line);
    BOOST_TEST(line == "t,wall,fx,fy,fz,tx,ty,tz");
    // The last row: slipping, the belt pulled back by mu M g and pressed by M g. The torque about
    // the centre c, 10 mm below the belt (carried along with it: c_x = belt t): (x - c) x f with
    // x - c = (x_p - belt t, 0, 0.01) at the rod's centre of pressure x_p = x_rod - mu r (the
    // friction at the rod's underside tips it back: its normal forces shift by mu r to balance),
    // x_rod = mu g t^2 / 2: ty = 0.01 fx - (x_p - belt t) fz.
    std::string last;
    int rows = 0;
    while (std::getline(in, line)) last = line, ++rows;
    BOOST_TEST(rows >= 5);
    double t, fx, fy, fz, tx, ty, tz;
    int wall;
    BOOST_TEST_REQUIRE(std::sscanf(last.c_str(), "%lf,%d,%lf,%lf,%lf,%lf,%lf,%lf", &t, &wall, &fx, &fy, &fz, &tx, &ty, &tz) == 8);
    BOOST_TEST(wall == 0);
    BOOST_TEST(-fx == mu * -fz, boost::test_tools::tolerance(0.02));
    BOOST_TEST(std::abs(fy) < 1e-6 * std::abs(fz));
    BOOST_TEST(std::abs(tx) < 1e-6 * std::abs(fz) * 0.01);
    BOOST_TEST(ty == 0.01 * fx - (0.5 * mu * g * t * t - mu * 0.5 * d - belt * t) * fz, boost::test_tools::tolerance(0.01));
    std::ifstream contacts(dir / "out" / "contacts.csv");
    std::getline(contacts, line);
    BOOST_TEST(line == "a,b,x,y,z,nx,ny,nz,fn,ft");
    int n = 0;
    while (std::getline(contacts, line)) n += line.rfind("0,-1,", 0) == 0;
    BOOST_TEST(n == 5);  // every sphere of the rod on the belt (wall 0: b = -1)
    BOOST_TEST(fs::exists(dir / "out" / "vtk" / "contacts_000001.vtp"));
    BOOST_TEST(slurp(dir / "out" / "rods.pvd").find("part=\"2\"") != std::string::npos);
}

BOOST_AUTO_TEST_SUITE_END()
