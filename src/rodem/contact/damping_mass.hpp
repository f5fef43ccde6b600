// SPDX-License-Identifier: MIT
// The damping-mass policies of the contact kernel (MaterialSpec::damping_mass): the mass a
// contact's dashpot is tuned to. A force pass is compiled for one policy, chosen once per pass.
#pragma once
#include "rodem/scene/scene.hpp"

namespace rodem::damping {

/// The effective mass at the contact point (translation and rotation of both bodies along the
/// normal), shared by the contacts two bodies have at once: a compound contact
/// (contact/compound.hpp). The default.
struct Contact {
    static constexpr bool rotational = true;
    static constexpr bool compound = true;
};
/// The effective mass at the contact point, every sphere contact tuned alone (the classic
/// multi-sphere damping, kept for comparison).
struct Isolated {
    static constexpr bool rotational = true;
    static constexpr bool compound = false;
};
/// The bodies' own masses, as most codes do.
struct Body {
    static constexpr bool rotational = false;
    static constexpr bool compound = false;
};

/// Calls f.template operator()<Policy>() with the policy of `kind`.
template <class F>
void with_policy(DampingMassKind kind, F&& f) {
    switch (kind) {
        case DampingMassKind::contact: f.template operator()<Contact>(); break;
        case DampingMassKind::isolated: f.template operator()<Isolated>(); break;
        case DampingMassKind::body: f.template operator()<Body>(); break;
    }
}

}  // namespace rodem::damping
