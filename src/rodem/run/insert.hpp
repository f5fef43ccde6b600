// SPDX-License-Identifier: MIT
// "Layering" (the paper's hopper fill): a source pours rods into a box at a given rate, at uniformly random
// centres and orientations drawn from its own seeded generator, never overlapping anything. A rod
// that finds no free place in max_tries candidates is deferred to a later step; one still not
// placed when the source stops is dropped (counted). Everything is a function of the seed and of
// the solver state, so a run and its restart from a checkpoint pour the same rods.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "rodem/scene/scene.hpp"
#include "rodem/parallel/domain.hpp"
#include "rodem/solver.hpp"

namespace rodem {

/// xoshiro256** (Blackman and Vigna), seeded by splitmix64: small, fast, and its whole state is
/// four words, so checkpoints hold it exactly.
struct Rng {
    std::array<std::uint64_t, 4> s{};

    explicit Rng(std::uint64_t seed = 1) {
        for (auto& w : s) {
            seed += 0x9e3779b97f4a7c15ULL;
            std::uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
            w = z ^ (z >> 31);
        }
    }
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
        const std::uint64_t t = s[1] << 17;
        s[2] ^= s[0], s[3] ^= s[1], s[1] ^= s[2], s[0] ^= s[3];
        s[2] ^= t;
        s[3] = rotl(s[3], 45);
        return result;
    }
    /// Uniform in [0, 1).
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

inline double rng_coord(Rng& rng, double lo, double hi) { return lo == hi ? lo : rng.uniform(lo, hi); }

/// Run-time state of one source (saved in checkpoints).
struct SourceState {
    Rng rng;
    long inserted = 0;  ///< rods placed
    long dropped = 0;   ///< rods given up (no free place before stop)
    long retry_step = 0;  ///< after a failed attempt, no new attempt before this step
};

/// A random unit axis: isotropic when max_angle = 90 deg, else within max_angle of the line of `axis`.
template <int Dim>
typename Space<Dim>::Vec random_axis(Rng& rng, const SourceSpec& src) {
    using Vec = typename Space<Dim>::Vec;
    const Vec pref = Space<Dim>::from_array(src.axis.data()).normalized();
    const double max = src.max_angle * std::numbers::pi / 180.0;
    return Space<Dim>::random_axis_near(pref, max, [&](double lo, double hi) { return rng.uniform(lo, hi); });
}

/// Whether a rod of `shape` at x with unit axis a would overlap anything now (by more than -gap).
template <int Dim>
bool rod_overlaps(Solver<Dim>& solver, const RodShape& shape, const typename Space<Dim>::Vec& x,
                  const typename Space<Dim>::Vec& a, double gap) {
    if (shape.is_capsule()) return solver.overlaps_anything(x, a, 0.5 * shape.L_core, shape.r(), gap);
    for (int k = 0; k < shape.N; ++k)
        if (solver.overlaps_anything(x + shape.offset(k) * a, shape.r(), gap)) return true;
    return false;
}

/// rod_overlaps over every process of a distributed run (each tests the bodies it holds; every
/// body is held by its owner, so together they test what a serial run does). Collective.
template <int Dim>
bool rod_overlaps_anywhere(Solver<Dim>& solver, const RodShape& shape, const typename Space<Dim>::Vec& x,
                           const typename Space<Dim>::Vec& a, double gap) {
    const bool here = rod_overlaps(solver, shape, x, a, gap);
    return solver.domain() ? solver.domain()->comm().any(here) : here;
}

/// Pours what source `src` owes at the solver's current time; returns the rods placed.
template <int Dim>
int pour(Solver<Dim>& solver, const SourceSpec& src, SourceState& st) {
    const double t = solver.time();
    if (t < src.start) return 0;
    const long total = src.total();
    const bool last_chance = t + solver.dt() >= src.stop;
    const long due = last_chance ? total : std::min(total, static_cast<long>(std::floor((t - src.start) * src.rate)) + 1);
    if (st.inserted + st.dropped >= due || (solver.steps() < st.retry_step && !last_chance)) return 0;
    const RodShape shape = src.rod.shape();
    using Vec = typename Space<Dim>::Vec;
    const Vec lo = Space<Dim>::from_array(src.region_min.data());
    const Vec hi = Space<Dim>::from_array(src.region_max.data());
    int placed = 0;
    while (st.inserted + st.dropped < due) {
        bool ok = false;
        for (int k = 0; k < src.max_tries && !ok; ++k) {
            Vec x;
            for (int c = 0; c < Dim; ++c) x[c] = rng_coord(st.rng, lo[c], hi[c]);
            const Vec a = random_axis<Dim>(st.rng, src);
            if (rod_overlaps_anywhere(solver, shape, x, a, src.gap)) continue;
            RodSpec rod = src.rod;
            for (int c = 0; c < Dim; ++c) rod.position[c] = x[c], rod.axis[c] = a[c];
            solver.add_body(rod);
            ok = true;
        }
        if (ok) {
            ++st.inserted, ++placed;
            continue;
        }
        if (last_chance) {  // this rod is given up; the others still get their tries
            ++st.dropped;
            continue;
        }
        // Deferred: try again after a tenth of the mean interval between rods.
        st.retry_step = solver.steps() + std::max(1L, std::lround(0.1 / (src.rate * solver.dt())));
        break;
    }
    return placed;
}

}  // namespace rodem
