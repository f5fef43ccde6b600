// SPDX-License-Identifier: MIT
// The normal laws a scene can name (material `contact`), registered once: a law is a header in
// contact/ (its keyword, its material keys, force, coefficients, tangent stiffness, force
// exponent, contact time, stable fraction and mix of two materials; see linear_dashpot.hpp) plus
// its entry in NormalLaws. The loader's `contact` choice, the laws' keys in the key table, the
// material reader and the restart contract all come from this list. The solver keeps one table
// of material pairs for the scene's law and compiles its force pass once per law (std::visit),
// so the contact loop never branches on the law.
#pragma once
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "rodem/contact/hertz.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem {

/// Law::mix of every ordered pair of materials (a, b), at a * n + b (a normal law, or the
/// tangential parameters PairFriction).
template <class Law>
std::vector<Law> pair_table(const std::vector<MaterialSpec>& mats) {
    const std::size_t n = mats.size();
    std::vector<Law> t(n * n);
    for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = 0; b < n; ++b) t[a * n + b] = Law::mix(mats[a], mats[b]);
    return t;
}

template <class... Laws>
struct LawList {
    /// The material-pair table of one of the laws.
    using Table = std::variant<std::vector<Laws>...>;

    /// The table of the law the materials name (the first material's: the loader requires one
    /// law per scene).
    static Table table(const std::vector<MaterialSpec>& mats) {
        Table t;
        ((mats.front().contact == Laws::keyword ? (t = pair_table<Laws>(mats), 0) : 0), ...);
        return t;
    }
    /// Calls f(std::type_identity<Law>{}) for each law, in the list's order.
    template <class F>
    static void each(F&& f) {
        (f(std::type_identity<Laws>{}), ...);
    }
    /// The keywords, in the list's order.
    static std::vector<std::string_view> keywords() { return {Laws::keyword...}; }
    /// The position of a keyword in the list (what checkpoints write), -1 for none.
    static int index_of(std::string_view keyword) {
        int i = 0, found = -1;
        ((keyword == Laws::keyword ? found = i : 0, ++i), ...);
        return found;
    }
    /// k_t / k_n of a material that gives none: its law's default.
    static double default_tangential_ratio(const MaterialSpec& m) {
        double r = 0.0;
        ((m.contact == Laws::keyword ? r = Laws::default_tangential_ratio(m) : 0.0), ...);
        return r;
    }
};

using NormalLaws = LawList<LinearDashpot, Hertz>;

}  // namespace rodem
