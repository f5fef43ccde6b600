// SPDX-License-Identifier: MIT
// stress.csv: one row of the box's stress (rodem/stress.hpp) per sample (a CsvSeries).
#pragma once
#include <string>

#include "rodem/stress.hpp"

namespace rodem {

/// The header and one row of stress.csv (the symmetric part; 2D leaves the z entries zero).
inline constexpr const char* stress_header = "t,sxx,syy,szz,sxy,sxz,syz,pressure,mu,I,packing_fraction\n";
template <int Dim>
std::string stress_row(const Solver<Dim>& solver);

}  // namespace rodem
