// SPDX-License-Identifier: MIT
// chute_kernel: a probe for the chute target (rodem at least 1.5x LAMMPS on one thread,
// docs/performance.md). Not rodem's solver: a kernel written for single spheres only, to tell how much of the
// gap to LAMMPS is the rigid-body solver's generality and how much the contact physics itself,
// on this machine. Nothing else uses it.
//
// window=1 (default): the contact physics of rodem's solver on the chute (bench_chute), through
// the same law value types: LinearDashpot's window-averaged normal force with the pair's damping
// for the body masses, CundallStrack's spring, velocities predicted at the force time, velocity
// Verlet; pairs are kept for the law only where the window can reach an overlap (within
// 2 v_max dt and within dt/2 of the pair's relative speed; the solver's own bounds are per body
// in its first sweep, per pair after it). exact=1: the forces and torques summed as rodem's
// solver sums them (exact_sum.hpp: the same bits in any order), else plain sums. window=0: the
// force sampled at the step's midpoint and only for overlapping pairs, as LAMMPS's
// gran/hooke/history does (cheaper, first order at a contact's start and end).
// Left out, as only a rigid-body code of any shape or a guarded solver needs them: bodies made
// of spheres (orientation, world inertia, sphere placement), walls, guards (overlap, speed,
// finiteness), grown skins, the slots of a team's blocks, the state format. One
// thread; a half list rebuilt once a sphere has moved half the skin (LAMMPS's criterion),
// springs carried over by merging the sorted old and new lists, spheres sorted along the bins
// once at the start; what a pair reads of its second sphere (position, radius, predicted
// velocity, spin speed) in one 64-byte record.
//
//   bench_chute_kernel [data=/path/data.chute] steps=1000 [ke_every=100] [window=0] [exact=1]
// Without data=, the data file is $RODEM_CHUTE_DIR/data.chute (bench/README.md).
// Prints the kinetic energies every ke_every steps (to compare with bench_chute and LAMMPS's log)
// and `RESULT code=kernel window=W ... sphere_steps_per_s=...`; bench/bench_chute_kernel.sh
// runs it alternating with bench_chute and LAMMPS.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <numeric>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "chute_common.hpp"
#include "rodem/contact/tangential.hpp"
#include "rodem/exact_sum.hpp"

using namespace rodem;
using V3 = Eigen::Vector3d;

namespace {

struct Pair {
    int i, j;
    int image;  // index into the 9 periodic shifts (x, y)
    int touch;  // the spring may be non-zero
};

struct Probe {
    // Spheres [0, n_mobile) move, [n_mobile, n) are the frozen base.
    int n = 0, n_mobile = 0;
    // What a pair reads of its second sphere, in one cache line: position, radius, predicted
    // velocity, and the spin's share of its surface speed.
    struct alignas(64) Hot {
        V3 x;
        double r;
        V3 vp;
        double spin;
    };
    std::vector<Hot> hot;
    std::vector<V3> v, w, f, t, wp, x_built;
    // exact: the contact sums kept apart in exact parts (fine steps far below the chute's forces).
    bool exact = false;
    std::vector<ExactSum<V3>> f_sum, t_sum;
    const SumGrid grid_f = SumGrid::with_fine_step(1e-20), grid_t = SumGrid::with_fine_step(1e-22);
    std::vector<double> inv_m, inv_i, m;
    V3 lo, hi, g;
    double dt = 1e-4, skin = 0.1;
    double k_n = 0, mu = 0, kt_ratio = 0;  // (from bench::ChuteMaterials)
    LinearDashpot law_mm, law_mb;
    std::vector<Pair> pairs, old_pairs;
    std::vector<int> cand;
    std::vector<V3> xi, old_xi;
    V3 shift[9];
    bool window = true;  ///< rodem's window-averaged law (else the midpoint force)
    long builds = 0;
    long n_law = 0, n_active = 0;  ///< pairs given to the law, and pushing, summed over the steps
    double v_max_sum = 0.0;
    // Bins.
    double bin = 0;
    int nb[3] = {0, 0, 0};
    double zlo = 0;
    std::vector<int> bin_first, bin_atoms, atom_bin;

    int bin_of(const V3& p, int c[3]) const {
        c[0] = std::clamp(static_cast<int>((p[0] - lo[0]) / bin), 0, nb[0] - 1);
        c[1] = std::clamp(static_cast<int>((p[1] - lo[1]) / bin), 0, nb[1] - 1);
        c[2] = std::clamp(static_cast<int>((p[2] - zlo) / bin), 0, nb[2] - 1);
        return (c[2] * nb[1] + c[1]) * nb[0] + c[0];
    }

    void build() {
        ++builds;
        for (int i = 0; i < n_mobile; ++i)
            for (int a = 0; a < 2; ++a) {
                const double l = hi[a] - lo[a];
                hot[i].x[a] -= l * std::floor((hot[i].x[a] - lo[a]) / l);
                if (hot[i].x[a] >= hi[a]) hot[i].x[a] = lo[a];
            }
        double r_max = 0.0;
        for (const Hot& h : hot) r_max = std::max(r_max, h.r);
        const double cut = 2 * r_max + skin;
        nb[0] = std::max(3, static_cast<int>((hi[0] - lo[0]) / cut));
        nb[1] = std::max(3, static_cast<int>((hi[1] - lo[1]) / cut));
        bin = std::max((hi[0] - lo[0]) / nb[0], (hi[1] - lo[1]) / nb[1]);
        bin = std::max(bin, cut);
        zlo = 1e300;
        double zhi = -1e300;
        for (int i = 0; i < n; ++i) zlo = std::min(zlo, hot[i].x[2]), zhi = std::max(zhi, hot[i].x[2]);
        nb[2] = static_cast<int>((zhi - zlo) / bin) + 1;
        const int n_bins = nb[0] * nb[1] * nb[2];
        bin_first.assign(n_bins + 1, 0);
        atom_bin.resize(n);
        int c[3];
        for (int i = 0; i < n; ++i) ++bin_first[(atom_bin[i] = bin_of(hot[i].x, c)) + 1];
        for (int b = 0; b < n_bins; ++b) bin_first[b + 1] += bin_first[b];
        bin_atoms.resize(n);
        {
            std::vector<int> fill(bin_first.begin(), bin_first.end() - 1);
            for (int i = 0; i < n; ++i) bin_atoms[fill[atom_bin[i]]++] = i;
        }
        std::swap(pairs, old_pairs);
        std::swap(xi, old_xi);
        pairs.clear();
        xi.clear();
        const double cut2 = cut * cut;
        std::size_t o = 0;  // merge cursor into old_pairs (both sorted by (i, j))
        int js[512], imgs[512];
        for (int i = 0; i < n; ++i) {
            bin_of(hot[i].x, c);
            int cnt = 0;
            for (int dz = -1; dz <= 1; ++dz) {
                const int cz = c[2] + dz;
                if (cz < 0 || cz >= nb[2]) continue;
                for (int dy = -1; dy <= 1; ++dy) {
                    int cy = c[1] + dy, iy = 0;
                    if (cy < 0) cy += nb[1], iy = 1;  // (the bin across the periodic face: j seen shifted)
                    else if (cy >= nb[1]) cy -= nb[1], iy = 2;
                    for (int dx = -1; dx <= 1; ++dx) {
                        int cx = c[0] + dx, ix = 0;
                        if (cx < 0) cx += nb[0], ix = 1;
                        else if (cx >= nb[0]) cx -= nb[0], ix = 2;
                        const int img = iy * 3 + ix;
                        const int b = (cz * nb[1] + cy) * nb[0] + cx;
                        for (int q = bin_first[b]; q < bin_first[b + 1]; ++q) {
                            const int j = bin_atoms[q];
                            if (j <= i || (i >= n_mobile && j >= n_mobile)) continue;
                            const V3 d = hot[j].x + shift[img] - hot[i].x;
                            if (d.squaredNorm() >= cut2) continue;
                            if (cnt == 512) throw std::runtime_error("more than 512 neighbours of one sphere");
                            js[cnt] = j, imgs[cnt] = img, ++cnt;
                        }
                    }
                }
            }
            // Sort this sphere's partners by index (insertion sort: a handful).
            for (int a = 1; a < cnt; ++a)
                for (int b2 = a; b2 > 0 && js[b2 - 1] > js[b2]; --b2) std::swap(js[b2 - 1], js[b2]), std::swap(imgs[b2 - 1], imgs[b2]);
            for (int a = 0; a < cnt; ++a) {
                Pair p{i, js[a], imgs[a], 0};
                V3 s = V3::Zero();
                while (o < old_pairs.size() &&
                       (old_pairs[o].i < i || (old_pairs[o].i == i && old_pairs[o].j < p.j)))
                    ++o;
                if (o < old_pairs.size() && old_pairs[o].i == i && old_pairs[o].j == p.j && old_pairs[o].touch)
                    s = old_xi[o], p.touch = 1;
                pairs.push_back(p);
                xi.push_back(s);
            }
        }
        x_built.resize(n);
        for (int i = 0; i < n; ++i) x_built[i] = hot[i].x;
    }

    /// Renumbers the spheres in bin order (mobile first, then the base), once.
    void sort_spheres() {
        build();
        std::vector<int> order(n);
        std::iota(order.begin(), order.end(), 0);
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
            const bool fa = a >= n_mobile, fb = b >= n_mobile;
            return fa != fb ? fb : atom_bin[a] < atom_bin[b];
        });
        auto perm = [&](auto& vec) {
            auto copy = vec;
            for (int k = 0; k < n; ++k) vec[k] = copy[order[k]];
        };
        perm(hot), perm(v), perm(w), perm(f), perm(t), perm(wp), perm(inv_m), perm(inv_i), perm(m);
        pairs.clear(), xi.clear(), old_pairs.clear(), old_xi.clear();
        builds = 0;
        build();
    }

    /// Window: rodem's window-averaged law (contacts found up to 2 v_max dt before they touch);
    /// without it the force is sampled at the step's midpoint, as LAMMPS does (a cost comparison only).
    template <bool Window>
    void forces() {
        for (int i = 0; i < n_mobile; ++i) f[i] = m[i] * g, t[i].setZero();
        // The law's damping for the pair's effective mass, kept while consecutive pairs share it.
        double last_inv = -1.0;
        const LinearDashpot* last_law = nullptr;
        LinearDashpot::Coeffs cf{};
        // The window reaches a positive overlap only within 2 v_max dt of touching.
        double v_max = 0.0;
        for (int i = 0; i < n_mobile; ++i) {
            hot[i].spin = wp[i].norm() * hot[i].r;
            v_max = std::max(v_max, hot[i].vp.norm() + hot[i].spin);
        }
        v_max_sum += v_max;
        const double margin = Window ? 2.0 * v_max * dt : 0.0;
        // Most listed pairs do not touch: a first sweep without an unpredictable branch keeps
        // the near ones, the contact loop visits only those.
        const std::size_t np = pairs.size();
        cand.resize(np);
        std::size_t nc = 0;
        for (std::size_t k = 0; k < np; ++k) {
            Pair& p = pairs[k];
            const Hot &a = hot[p.i], &b = hot[p.j];
            const V3 d = b.x + shift[p.image] - a.x;
            double reach = a.r + b.r;
            if constexpr (Window) reach += std::min(margin, 0.505 * dt * ((b.vp - a.vp).norm() + a.spin + b.spin));
            const bool near = d.squaredNorm() < reach * reach;
            cand[nc] = static_cast<int>(k);
            nc += near;
            if (static_cast<int>(!near) & p.touch) xi[k].setZero(), p.touch = 0;
        }
        for (std::size_t c = 0; c < nc; ++c) {
            const std::size_t k = static_cast<std::size_t>(cand[c]);
            Pair& p = pairs[k];
            const int i = p.i, j = p.j;
            const V3 d = hot[j].x + shift[p.image] - hot[i].x;
            const double rs = hot[i].r + hot[j].r;
            const double d2 = d.squaredNorm();
            const double dist = std::sqrt(d2);
            if constexpr (Window) {
                // Apart: the window reaches an overlap only if the gap closes within dt/2 at the
                // pair's relative speed (levers at most r + gap/2: the 1 % slack covers them).
                if (dist > rs &&
                dist - rs >= 0.505 * dt * ((hot[j].vp - hot[i].vp).norm() + hot[i].spin + hot[j].spin)) {
                    if (p.touch) xi[k].setZero(), p.touch = 0;
                    continue;
                }
            }
            ++n_law;
            const V3 nrm = d * (1.0 / dist);
            const double delta = rs - dist;
            const V3 ra = (hot[i].r - 0.5 * delta) * nrm;
            const V3 rb = ra - d;
            const V3 v_rel = hot[j].vp + wp[j].cross(rb) - hot[i].vp - wp[i].cross(ra);
            const double delta_dot = -v_rel.dot(nrm);
            const double inv = inv_m[i] + inv_m[j];
            const bool base = j >= n_mobile;
            const LinearDashpot& law = base ? law_mb : law_mm;
            if (inv != last_inv || &law != last_law) last_inv = inv, last_law = &law, cf = law.coeffs(1.0 / inv, 0.0);
            NormalResult nr;
            if constexpr (Window) {
                nr = law.force(delta, delta_dot, dt, cf);
            } else {
                const double fn = law.k_n * delta + cf.gamma * delta_dot;
                if (fn > 0.0) nr = {fn, 1.0, law.k_n, cf.gamma, 1.0};
            }
            if (nr.active == 0.0) {
                if (p.touch) xi[k].setZero(), p.touch = 0;
                continue;
            }
            p.touch = 1;
            ++n_active;
            const V3 v_t = v_rel - v_rel.dot(nrm) * nrm;
            // The spring stretches with the half-step velocities (the base's are zero), as in the solver.
            const V3 u_rel = v[j] + w[j].cross(rb) - v[i] - w[i].cross(ra);
            const V3 u_t = u_rel - u_rel.dot(nrm) * nrm;
            const V3 fc = nr.force * nrm + CundallStrack::force(xi[k], nrm, u_t, v_t, kt_ratio * nr.stiffness, 0.0, mu,
                                                                nr.force, dt, nr.active);
            if (exact) {
                const auto fs = split(grid_f, fc);
                if (i < n_mobile) f_sum[i].subtract(fs), t_sum[i].subtract(split(grid_t, V3(ra.cross(fc))));
                if (!base) f_sum[j].add(fs), t_sum[j].add(split(grid_t, V3(rb.cross(fc))));
            } else {
                if (i < n_mobile) f[i] -= fc, t[i] -= ra.cross(fc);
                if (!base) f[j] += fc, t[j] += rb.cross(fc);
            }
        }
        if (exact)
            for (int i = 0; i < n_mobile; ++i) {
                f[i] += f_sum[i].value(), t[i] += t_sum[i].value();
                f_sum[i] = ExactSum<V3>::zero(), t_sum[i] = ExactSum<V3>::zero();
            }
    }

    void step() {
        const double h = 0.5 * dt;
        const double lim2 = 0.25 * skin * skin;
        bool rebuild = false;
        for (int i = 0; i < n_mobile; ++i) {
            v[i] += (h * inv_m[i]) * f[i];
            w[i] += (h * inv_i[i]) * t[i];
            hot[i].x += dt * v[i];
            hot[i].vp = v[i] + (h * inv_m[i]) * f[i];
            wp[i] = w[i] + (h * inv_i[i]) * t[i];
            rebuild |= (hot[i].x - x_built[i]).squaredNorm() > lim2;
        }
        if (rebuild) build();
        window ? forces<true>() : forces<false>();
        for (int i = 0; i < n_mobile; ++i) {
            v[i] += (h * inv_m[i]) * f[i];
            w[i] += (h * inv_i[i]) * t[i];
        }
    }
};

}  // namespace

int main(int argc, char** argv) try {
    const bench::Args args(argc, argv);
    const std::string path = bench::chute_data_path(args);
    const long steps = args.integer("steps", 1000);
    const long ke_every = args.integer("ke_every", 100);
    const bench::Data data = bench::read_data(path);

    // The materials of bench_chute, the pairs' restitutions as rodem's solver forms them (the
    // geometric mean of the two materials').
    Probe P;
    const bench::ChuteMaterials cm;
    P.k_n = cm.k_n, P.mu = cm.mu, P.kt_ratio = cm.kt_ratio;
    P.law_mm = LinearDashpot::from_restitution(P.k_n, std::sqrt(cm.e_mobile * cm.e_mobile));
    P.law_mb = LinearDashpot::from_restitution(P.k_n, std::sqrt(cm.e_mobile * cm.e_base));
    const Vec3 g = bench::chute_gravity();
    P.g = V3(g[0], g[1], g[2]);
    P.lo = V3(data.lo[0], data.lo[1], data.lo[2]);
    P.hi = V3(data.hi[0], data.hi[1], data.hi[2]);
    const double lx = P.hi[0] - P.lo[0], ly = P.hi[1] - P.lo[1];
    // image index iy * 3 + ix; 1: the neighbour bin wrapped from below (j is at +L: shift -L), 2: from above.
    const double sx[3] = {0.0, -lx, lx}, sy[3] = {0.0, -ly, ly};
    for (int iy = 0; iy < 3; ++iy)
        for (int ix = 0; ix < 3; ++ix) P.shift[iy * 3 + ix] = V3(sx[ix], sy[iy], 0.0);
    std::vector<const bench::Atom*> order;
    for (const auto& a : data.atoms)
        if (a.type != 2) order.push_back(&a);
    P.n_mobile = static_cast<int>(order.size());
    for (const auto& a : data.atoms)
        if (a.type == 2) order.push_back(&a);
    P.n = static_cast<int>(order.size());
    for (int k = 0; k < P.n; ++k) {
        const auto& a = *order[k];
        const bool frozen = k >= P.n_mobile;
        const double rad = 0.5 * a.d, mk = a.rho * std::numbers::pi / 6.0 * a.d * a.d * a.d;
        P.hot.push_back({V3(a.x[0], a.x[1], a.x[2]), rad, V3::Zero(), 0.0});
        P.v.push_back(frozen ? V3::Zero() : V3(a.v[0], a.v[1], a.v[2]));
        P.w.push_back(frozen ? V3::Zero() : V3(a.w[0], a.w[1], a.w[2]));
        P.m.push_back(mk);
        P.inv_m.push_back(frozen ? 0.0 : 1.0 / mk);
        P.inv_i.push_back(frozen ? 0.0 : 1.0 / (0.4 * mk * rad * rad));
    }
    P.f.assign(P.n, V3::Zero());
    P.t.assign(P.n, V3::Zero());
    for (int k = 0; k < P.n; ++k) P.hot[k].vp = P.v[k];
    P.wp = P.w;
    P.window = args.integer("window", 1) != 0;
    P.exact = args.integer("exact", 0) != 0;
    P.f_sum.assign(P.n, ExactSum<V3>::zero());
    P.t_sum.assign(P.n, ExactSum<V3>::zero());
    P.sort_spheres();
    P.window ? P.forces<true>() : P.forces<false>();

    auto energies = [&] {
        double ke = 0.0, er = 0.0;
        for (int i = 0; i < P.n_mobile; ++i) {
            ke += 0.5 * P.m[i] * P.v[i].squaredNorm();
            er += 0.5 * P.w[i].squaredNorm() / P.inv_i[i];
        }
        return std::pair{ke, er};
    };
    fmt::print("chute single-sphere kernel ({}): {} spheres ({} frozen), dt = {:g}, steps = {}, 1 thread\n",
               P.window ? "window-averaged law" : "midpoint force", P.n, P.n - P.n_mobile, P.dt, steps);
    const long builds0 = P.builds;
    const double loop_s = bench::timed_steps(steps, ke_every, [&] { P.step(); }, energies);
    const double rate = static_cast<double>(P.n) * static_cast<double>(steps) / loop_s;
    fmt::print("  loop {:.3f} s, {} neighbour builds, {} listed pairs; per step {:.0f} pairs given to the law, {:.0f} pushing, "
               "v_max {:.3g}\n", loop_s, P.builds - builds0, P.pairs.size(), double(P.n_law) / (steps + 1),
               double(P.n_active) / (steps + 1), P.v_max_sum / (steps + 1));
    fmt::print("RESULT code=kernel window={} exact={} threads=1 steps={} loop_s={:.6f} sphere_steps_per_s={:.6g}\n", P.window ? 1 : 0, P.exact ? 1 : 0, steps,
               loop_s, rate);
    return 0;
} catch (const std::exception& e) {
    std::cerr << "bench_chute_kernel: " << e.what() << '\n';
    return 1;
}
