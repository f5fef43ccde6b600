// SPDX-License-Identifier: MIT
// Solver<Dim>'s guards (the body gone non-finite or too fast, the largest overlap), in one process
// or over every process of a distributed run, and the step's reductions over the processes.
// Included by solver_impl.hpp only.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <string>

#include "rodem/parallel/domain.hpp"
#include "rodem/solver.hpp"

namespace rodem {

template <int Dim>
std::string Solver<Dim>::body_guard(int& failing) const {
    const auto& B = bodies_;
    for (int b : B.mobile) {
        const double v2 = B.v[b].squaredNorm();
        const bool finite = B.x[b].allFinite() && std::isfinite(v2) && std::isfinite(S::dot(B.l[b], B.l[b]));
        if (!finite || v2 > speed_limit * speed_limit) {
            failing = b;
            return fmt::format(
                "body {} at t = {:.9g} s (step {}): {}", B.id[b], t_, steps_,
                finite ? fmt::format("speed {:.4g} m/s exceeds the bound {:.4g} m/s", std::sqrt(v2), speed_limit)
                       : std::string("non-finite position, velocity or angular momentum"));
        }
    }
    failing = -1;
    return {};
}

template <int Dim>
std::string Solver<Dim>::overlap_message(long id, double ratio) const {
    return fmt::format("body {} at t = {:.9g} s (step {}): overlap {:.3g} of the diameter exceeds the limit {:.3g} "
                       "(time step too large or bodies inserted overlapping)",
                       id, t_, steps_, ratio, overlap_limit);
}

template <int Dim>
void Solver<Dim>::check_guards() {
    int failing = -1;
    std::string what = body_guard(failing);
    if (!what.empty()) throw SimulationError(what);
    const int b = pass_.max_overlap_body();
    if (pass_.max_overlap_ratio() > overlap_limit)
        throw SimulationError(overlap_message(b >= 0 ? bodies_.id[b] : -1, pass_.max_overlap_ratio()));
}

template <int Dim>
void Solver<Dim>::check_guards_everywhere(bool local_bad) {
    auto& comm = domain_->comm();
    if (!comm.any(local_bad)) return;
    // The body a serial run names: the lowest id gone wrong, else the largest overlap.
    int failing = -1;
    const std::string what = body_guard(failing);
    const double first = comm.min(failing >= 0 ? bodies_.id[failing] : std::numeric_limits<double>::infinity());
    if (std::isfinite(first)) {
        std::string message = failing >= 0 && bodies_.id[failing] == first ? what : std::string();
        for (const auto& m : comm.all_gather(message))
            if (!m.empty()) throw SimulationError(m);
    }
    const int b = pass_.max_overlap_body();
    const auto [ratio, id] = comm.max_loc(pass_.max_overlap_ratio(), b >= 0 ? bodies_.id[b] : -1);
    if (ratio > overlap_limit) throw SimulationError(overlap_message(id, ratio));
}

template <int Dim>
void Solver<Dim>::reduce_step(double& v_max, double& over_skin, double& spin, bool& stale) const {
    // One reduction a step: each one is a wait for the slowest process.
    double all[4] = {v_max, over_skin, spin, stale ? 1.0 : 0.0};
    domain_->comm().max(all, 4);
    v_max = all[0], over_skin = all[1], spin = all[2], stale = all[3] > 0.0;
}

}  // namespace rodem
