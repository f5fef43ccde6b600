// SPDX-License-Identifier: MIT
// The pressure control of a box periodic on every axis (no shear): every length follows the
// mean pressure (isotropic) or its own normal stress (`pressure_axes = "each"`) until the
// target is held; a small jamming compression is reproducible bit for bit, also across a
// checkpoint (the box lengths are in the state).
#include <fmt/format.h>

#include <boost/test/unit_test.hpp>
#include <cmath>

#include "helpers.hpp"
#include "rodem/stress.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
constexpr double d = 1e-3;            // small sphere diameter [m]
constexpr double stiffness = 200.0;   // k_n [N/m]
constexpr double target = 2000.0;     // [Pa]: p d / k_n = 1e-2, overlaps of about 1e-2 d

/// Frictionless bidisperse spheres (d and 1.4 d, half each) on a jittered lattice filling a box
/// of n cells per axis (the x side `stretch` times longer), random velocities, at a pressure
/// target. The control's time, 0.1 s, makes its response to the bulk modulus (about 0.3 k_n / d)
/// slower than the sound's crossing of the box (a few contact times of 1.8e-4 s): 0.1 s x p /
/// (dimension x modulus), about 6 contact times; the loose box compresses at 1 / (0.1 s).
std::string box(int dim, int n, double stretch, const std::string& axes) {
    const double h = 1.6 * d, lx = stretch * n * h, l = n * h;
    const std::string p = dim == 3 ? "[true, true, true]" : "[true, true]";
    const std::string hi = dim == 3 ? fmt::format("[{:.17g}, {:.17g}, {:.17g}]", lx, l, l) : fmt::format("[{:.17g}, {:.17g}]", lx, l);
    std::string t = simulation(dim, 1.0,
                               fmt::format("periodic = {}\nbox_min = {}\nbox_max = {}\npressure = {}\npressure_time = 0.1\n"
                                           "steps_per_contact = 25\n{}",
                                           p, dim == 3 ? "[0.0, 0.0, 0.0]" : "[0.0, 0.0]", hi, target, axes)) +
                    fmt::format("[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = {}\nrestitution = 0.2\n",
                                stiffness);
    unsigned state = 2024;
    auto uniform = [&] {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / 16777216.0 - 0.5;
    };
    const int total = dim == 3 ? n * n * n : n * n;
    for (int k = 0; k < total; ++k) {
        const int i = k % n, j = (k / n) % n, m = dim == 3 ? k / (n * n) : j;
        const double x = (i + 0.5 + 0.1 * uniform()) * stretch * h, y = (j + 0.5 + 0.1 * uniform()) * h,
                     z = (m + 0.5 + 0.1 * uniform()) * h;
        const std::string pos = dim == 3 ? fmt::format("[{:.17g}, {:.17g}, {:.17g}]", x, y, z) : fmt::format("[{:.17g}, {:.17g}]", x, z);
        const std::string vel = dim == 3 ? fmt::format("[{:.17g}, {:.17g}, {:.17g}]", 0.05 * uniform(), 0.05 * uniform(), 0.05 * uniform())
                                         : fmt::format("[{:.17g}, {:.17g}]", 0.05 * uniform(), 0.05 * uniform());
        t += fmt::format("[[rod]]\nmaterial = \"m\"\nmodel = \"sphere\"\ndiameter = {}\nposition = {}\nvelocity = {}\n",
                         k % 2 ? 1.4 * d : d, pos, vel);
    }
    return t;
}

/// The mean stress tensor over `steps` steps, sampled at every control step.
template <int D>
Eigen::Matrix<double, D, D> mean_stress(Solver<D>& s, long steps) {
    Eigen::Matrix<double, D, D> m = Eigen::Matrix<double, D, D>::Zero();
    double n = 0.0;
    for (long k = 0; k < steps; ++k) {
        s.step();
        if (s.steps() % s.pressure_every == 0) m += box_stress(s).total(), n += 1.0;  // (the control's own sample)
    }
    return m / n;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(pressure_control)

BOOST_AUTO_TEST_CASE_TEMPLATE(isotropic_control_holds_the_target, T, Dims) {
    constexpr int D = T::value;
    auto s = make_solver<D>(box(D, D == 3 ? 5 : 8, 1.2, ""));
    const double phi0 = box_stress(s).packing_fraction, aspect0 = s.periodic().length(0) / s.periodic().length(D - 1);
    for (int k = 0; k < 30000; ++k) s.step();
    const auto sig = mean_stress(s, 10000);
    const double p = sig.trace() / D, phi = box_stress(s).packing_fraction;
    BOOST_TEST_MESSAGE(D << "D isotropic: phi " << phi0 << " -> " << phi << ", p " << p << " Pa (target " << target
                         << "), kinetic energy " << s.kinetic_energy() << " J");
    BOOST_TEST(phi > phi0 + 0.05);  // (it compressed the box)
    BOOST_TEST(p == target, boost::test_tools::tolerance(0.02));
    // Every length scaled alike: the box keeps its shape.
    BOOST_TEST(s.periodic().length(0) / s.periodic().length(D - 1) == aspect0, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(each_axis_control_holds_every_normal_stress, T, Dims) {
    constexpr int D = T::value;
    auto s = make_solver<D>(box(D, D == 3 ? 5 : 8, 1.5, "pressure_axes = \"each\"\n"));
    const double aspect0 = s.periodic().length(0) / s.periodic().length(D - 1);
    for (int k = 0; k < 30000; ++k) s.step();
    const auto sig = mean_stress(s, 10000);
    for (int a = 0; a < D; ++a) BOOST_TEST(sig(a, a) == target, boost::test_tools::tolerance(0.03));
    BOOST_TEST_MESSAGE(D << "D each axis: normal stresses " << sig.diagonal().transpose() << " Pa, aspect "
                         << aspect0 << " -> " << s.periodic().length(0) / s.periodic().length(D - 1));
    BOOST_TEST(std::abs(s.periodic().length(0) / s.periodic().length(D - 1) - aspect0) > 1e-3);  // (the axes moved apart)
}

BOOST_AUTO_TEST_CASE_TEMPLATE(a_jamming_compression_is_bit_for_bit, T, Dims) {
    constexpr int D = T::value;
    const std::string text = box(D, D == 3 ? 5 : 8, 1.0, "");
    auto a = make_solver<D>(text), b = make_solver<D>(text);
    for (int k = 0; k < 4000; ++k) a.step(), b.step();
    const std::string mid = a.save_state();
    BOOST_TEST((mid == b.save_state()));
    for (int k = 0; k < 4000; ++k) a.step();
    auto c = make_solver<D>(text);
    c.load_state(mid);
    for (int k = 0; k < 4000; ++k) c.step();
    BOOST_TEST(a.periodic().length(0) < b.periodic().length(0) * (1.0 - 1e-6));  // (the box moved since mid)
    BOOST_TEST((a.save_state() == c.save_state()));
}

BOOST_AUTO_TEST_SUITE_END()
