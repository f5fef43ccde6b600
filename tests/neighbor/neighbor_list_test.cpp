// SPDX-License-Identifier: MIT
// The neighbour list's two pair searches (by spheres in a cell grid, by whole rods with an
// index window per sphere) list the same pairs in the same order, on random jumbles of every
// body kind (superposed and bumpy rods of several N, s and d, spheres, capsules, fixed bodies),
// and both list exactly the pairs a scan of all sphere pairs finds; a pile run with either
// search ends in the same state, bit for bit. Either search on two threads lists what it lists on one.
#include <omp.h>

#include <boost/test/unit_test.hpp>
#include <random>

#include "../helpers.hpp"
#include "rodem/neighbor/neighbor_list.hpp"

using namespace rodem;
using namespace rodem::test;

namespace {
template <int D>
Scene jumble(unsigned seed, int n_bodies, double box) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Scene scene;
    scene.path = "jumble";
    scene.simulation.dimension = D;
    scene.simulation.time_step = 1e-8;
    scene.simulation.skin = 0.3e-3;
    MaterialSpec m;
    m.name = "m";
    m.density = 2500.0;
    m.stiffness = 2e5;
    m.restitution = 0.8;
    m.friction = 0.3;
    scene.materials.push_back(m);
    for (int k = 0; k < n_bodies; ++k) {
        RodSpec r;
        const int kind = k % 5;
        r.diameter = kind == 1 ? 0.6e-3 : 1e-3;
        if (kind == 2) {
            r.model = RodModel::sphere;
        } else if (kind == 3) {
            r.model = RodModel::spherocylinder;
            r.diameter = 0.8e-3;
            r.length = 1e-3 + 2e-3 * u(rng);
        } else {
            r.spheres = 2 + static_cast<int>(10 * u(rng));
            r.spacing = r.diameter * (kind == 4 ? 1.0 : 0.25 + 0.7 * u(rng));
            r.model = kind == 4 ? RodModel::bumpy : RodModel::superposed;
        }
        r.fixed = k % 7 == 3;
        for (int a = 0; a < D; ++a) r.position[a] = box * u(rng);
        for (int a = 0; a < D; ++a) r.axis[a] = u(rng) - 0.5;
        if (D == 2) r.axis[2] = 0.0;
        if (k % 11 == 0) r.axis = {1.0, 0.0, 0.0};  // some exactly aligned, parallel to others
        scene.rods.push_back(r);
    }
    return scene;
}

template <int D>
std::vector<std::array<int, 5>> listed(const Bodies<D>& b, double skin, int rod_search, bool& by_rods,
                                       int threads = 1) {
    NeighborList<D> nl;
    nl.skin = skin;
    nl.rod_search = rod_search;
    nl.parallel_spheres = threads > 1 ? 1 : 1 << 30;  // each thread searches a run of bodies / spheres
    omp_set_num_threads(threads);
    nl.build(b, {}, 0.0);
    omp_set_num_threads(2);
    by_rods = nl.searched_by_rods();
    std::vector<std::array<int, 5>> out;
    for (const auto& p : nl.pairs) out.push_back({p.i, p.j, p.bi, p.bj, p.image});
    return out;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(neighbor_list)

BOOST_AUTO_TEST_CASE_TEMPLATE(rod_search_lists_what_the_sphere_grid_lists, T, Dims) {
    constexpr int D = T::value;
    long total = 0;
    for (unsigned seed = 1; seed <= 6; ++seed) {
        // Dense (many overlapping rods) and sparse jumbles.
        const Solver<D> solver(jumble<D>(seed, seed % 2 ? 150 : 60, seed % 2 ? 8e-3 : 20e-3));
        const auto& b = solver.bodies();
        const double skin = solver.neighbors().skin;
        bool by_rods_0 = true, by_rods_1 = false;
        const auto spheres = listed<D>(b, skin, 0, by_rods_0);
        const auto rods = listed<D>(b, skin, 1, by_rods_1);
        BOOST_TEST(!by_rods_0);
        BOOST_TEST(by_rods_1);
        BOOST_TEST(spheres.size() == rods.size());
        BOOST_TEST((spheres == rods));
        bool by_rods_2 = false, by_rods_3 = true;
        BOOST_TEST((listed<D>(b, skin, 1, by_rods_2, 2) == rods));  // two threads, joined in order
        BOOST_TEST((listed<D>(b, skin, 0, by_rods_3, 2) == spheres));
        BOOST_TEST((by_rods_2 && !by_rods_3));
        // Every pair of spheres of different bodies (not both fixed, no capsule) within the cut.
        long scanned = 0, listed_plain = 0;
        for (int i = 0; i < b.n_spheres(); ++i)
            for (int j = i + 1; j < b.n_spheres(); ++j) {
                const int bi = b.sphere_body[i], bj = b.sphere_body[j];
                if (bi == bj || (b.fixed[bi] && b.fixed[bj])) continue;
                if (b.sphere_half_length[i] > 0.0 || b.sphere_half_length[j] > 0.0) continue;
                const double cut = b.sphere_r[i] + b.sphere_r[j] + skin;
                scanned += (b.sphere_x[j] - b.sphere_x[i]).squaredNorm() < cut * cut;
            }
        for (const auto& p : rods) listed_plain += b.sphere_half_length[p[0]] == 0.0 && b.sphere_half_length[p[1]] == 0.0;
        BOOST_TEST(listed_plain == scanned);
        total += static_cast<long>(rods.size());
    }
    BOOST_TEST(total > 1000);  // the jumbles do list pairs
}

BOOST_AUTO_TEST_CASE_TEMPLATE(a_pile_runs_the_same_with_either_search, T, Dims) {
    constexpr int D = T::value;
    std::string t = simulation(D, 1.0, "gravity = " + vec(D, 0, -9.81)) + material("friction = 0.5");
    for (int n = 0; n < 30; ++n)
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 7\nspacing = 0.5e-3\nposition = " +
             vec(D, 4.2e-3 * (n % 5) + 0.3e-3 * (n / 5), 1e-3 + 1.5e-3 * (n / 5)) + "\naxis = " +
             vec(D, 1.0, 0.03 * (n % 3) - 0.03) + "\n";
    t += floor_wall(D);
    auto by_spheres = make_solver<D>(t), by_rods = make_solver<D>(t);
    by_spheres.rod_search = 0;
    by_rods.rod_search = 1;
    const long builds0 = by_rods.neighbors().n_builds;
    for (int k = 0; k < 100000 && by_rods.neighbors().n_builds < builds0 + 4; ++k) by_spheres.step(), by_rods.step();
    BOOST_TEST(by_rods.neighbors().n_builds >= builds0 + 4);  // rebuilt as the pile falls
    BOOST_TEST(by_rods.neighbors().searched_by_rods());
    BOOST_TEST(!by_spheres.neighbors().searched_by_rods());
    BOOST_TEST((by_spheres.save_state() == by_rods.save_state()));
}

BOOST_AUTO_TEST_SUITE_END()
