// SPDX-License-Identifier: MIT
// The serial Partition: one rank, whose box is all of space from the start.
#include <stdexcept>

#include "rodem/parallel/partition.hpp"

namespace rodem::parallel {

template <int Dim>
void Partition<Dim>::balance(Comm&, const std::vector<Point>& points, const std::vector<double>& weights,
                             const std::vector<long>& ids) {
    if (weights.size() != points.size() || ids.size() != points.size())
        throw std::invalid_argument("Partition::balance: points, weights and ids differ in number");
}

template class Partition<2>;
template class Partition<3>;

}  // namespace rodem::parallel
