// SPDX-License-Identifier: MIT
// stress.csv: one row of the box's stress (rodem/stress.hpp) per sample, written whole.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "rodem/stress.hpp"

namespace rodem {

/// The header and one row of stress.csv (the symmetric part; 2D leaves the z entries zero).
inline constexpr const char* stress_header = "t,sxx,syy,szz,sxy,sxz,syz,pressure,mu,I,packing_fraction\n";
template <int Dim>
std::string stress_row(const Solver<Dim>& solver);

/// stress.csv of a run: a row every `every` steps (and at the start), the file written whole
/// with the other series (at checkpoints and at the end). A restart keeps the rows that the
/// first of `earlier` that exists holds up to the checkpoint's time (the output directory's
/// file, else that of the run that wrote the checkpoint).
class StressSeries {
  public:
    StressSeries(std::filesystem::path file, long every, const std::vector<std::filesystem::path>& earlier,
                 double t_restart);
    bool due(long step) const { return every_ > 0 && step % every_ == 0; }
    template <int Dim>
    void sample(const Solver<Dim>& solver) {
        rows_ += stress_row(solver);
    }
    void write() const;

  private:
    std::filesystem::path file_;
    long every_;
    std::string rows_;
};

}  // namespace rodem
