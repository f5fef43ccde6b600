// SPDX-License-Identifier: MIT
// Explicit instantiation for Dim = 2 (a translation unit of its own: the two build in parallel).
#include "rodem/detail/solver_impl.hpp"
#include "rodem/parallel/detail/domain_impl.hpp"

namespace rodem {
template class Solver<2>;
template class Domain<2>;
}
