// SPDX-License-Identifier: MIT
// Order-free sums of the contact forces: each body's force and torque come out the same whatever
// the order its contacts are added in (any number of threads, any domain decomposition, any list
// layout), so that a run's bits depend on the physics alone.
//
// Each term is split without error into a multiple of a coarse grid step and a remainder rounded
// to a fine step (2^-40 of the coarse one); both parts are summed in doubles, and the sums of
// multiples of one step are exact, so any order gives the same two sums (Demmel and Nguyen's
// reproducible summation, with two bins). The fine step is chosen per scene far below the
// forces that matter (Solver: 2^-72 of a contact at an overlap of a millionth of a diameter);
// the sums stay exact up to 2^92 fine steps, beyond any force the guards let through. A NaN or
// infinite term makes the sum NaN, as a plain sum would.
#pragma once
#include <cmath>

#include <Eigen/Dense>

namespace rodem {

/// The two grid steps of an exact sum, as the constants that round to them: adding and
/// subtracting 1.5 * 2^52 step rounds a double of magnitude below 2^51 step to a multiple of
/// step (round to nearest, which every rodem build uses).
struct SumGrid {
    double round_hi = 0.0, round_lo = 0.0;
    /// The grid whose fine step is the power of two at or below `fine` [the sum's unit].
    static SumGrid with_fine_step(double fine) {
        int e = 0;
        std::frexp(fine, &e);
        e = e < -1000 ? -1000 : e - 1;  // 2^e <= fine (clamped above the subnormals)
        return {std::ldexp(1.5, 52 + 40 + e), std::ldexp(1.5, 52 + e)};
    }
    /// The same grid in a unit `scale` times larger (a torque's from a force's: times a length),
    /// scale rounded to a power of two.
    SumGrid times(double scale) const {
        int e = 0;
        std::frexp(scale, &e);
        return {std::ldexp(round_hi, e - 1), std::ldexp(round_lo, e - 1)};
    }
};

/// An exact sum of scalars, vectors or matrices T: the coarse part and the fine remainder.
template <class T>
struct ExactSum {
    T hi, lo;
    static ExactSum zero() {
        if constexpr (std::is_arithmetic_v<T>)
            return {0.0, 0.0};
        else
            return {T::Zero(), T::Zero()};
    }
    /// The sum's value (one rounding of the two exact parts).
    T value() const {
        if constexpr (std::is_arithmetic_v<T>)
            return hi + lo;
        else
            return T(hi + lo);
    }
    /// Adds an exact sum of the same grid (a share kept apart, e.g. a boundary slot).
    [[gnu::always_inline]] void add(const ExactSum& o) {
        hi += o.hi;
        lo += o.lo;
    }
    [[gnu::always_inline]] void subtract(const ExactSum& o) {
        hi -= o.hi;
        lo -= o.lo;
    }
};

/// Splits x into its two grid parts (x = hi + lo + what lies below the fine step).
[[gnu::always_inline]] inline ExactSum<double> split(const SumGrid& g, double x) {
    const double hi = (x + g.round_hi) - g.round_hi;
    const double lo = ((x - hi) + g.round_lo) - g.round_lo;  // (x - hi is exact)
    return {hi, lo};
}
// Coefficient by coefficient: the compiler inlines it (an Eigen expression assigned to each part
// was an out-of-line call per contact).
template <class Derived>
[[gnu::always_inline]] inline auto split(const SumGrid& g, const Eigen::MatrixBase<Derived>& x) {
    using T = typename Derived::PlainObject;
    const T v = x;
    ExactSum<T> s;
    for (Eigen::Index k = 0; k < v.size(); ++k) {
        const ExactSum<double> p = split(g, v.coeff(k));
        s.hi.coeffRef(k) = p.hi, s.lo.coeffRef(k) = p.lo;
    }
    return s;
}

}  // namespace rodem
