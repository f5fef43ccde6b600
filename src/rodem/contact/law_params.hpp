// SPDX-License-Identifier: MIT
// LawParam: one material parameter a normal law reads from a [[material]] table. A law lists its
// own (`params`), and the key table, the material reader and the restart contract are made from
// those lists (normal_laws.hpp), so a new law's keys live in the law's file.
#pragma once
#include <limits>

#include "rodem/scene/scene.hpp"

namespace rodem {

struct LawParam {
    static constexpr double required = std::numeric_limits<double>::quiet_NaN();
    static constexpr double unbounded = std::numeric_limits<double>::infinity();
    const char* key;             ///< the [[material]] key
    double MaterialSpec::*field;  ///< where the loader puts it
    const char* unit;            ///< as the key table prints it ("" for none)
    double lo, hi;               ///< the value must lie in the open interval (lo, hi)
    double fallback;             ///< the default; `required` when the law needs the key
    const char* doc;             ///< one sentence for docs/scenes.md
    bool is_required() const { return fallback != fallback; }
};

}  // namespace rodem
