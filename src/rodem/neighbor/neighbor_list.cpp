// SPDX-License-Identifier: MIT
// NeighborList<Dim>'s builds, compiled once per dimension: their small members
// (neighbor_helpers.hpp), the pair search (neighbor_pairs.hpp), the lists' upkeep
// (neighbor_upkeep.hpp) and their state (neighbor_state.hpp). The header keeps inline what the
// step calls per body.
#include "rodem/neighbor/detail/neighbor_helpers.hpp"
#include "rodem/neighbor/detail/neighbor_pairs.hpp"
#include "rodem/neighbor/detail/neighbor_state.hpp"
#include "rodem/neighbor/detail/neighbor_upkeep.hpp"

namespace rodem {
template class NeighborList<2>;
template class NeighborList<3>;
}  // namespace rodem
