// SPDX-License-Identifier: MIT
// The serial Comm: one rank, every reduction the value itself, nothing ever sent.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "rodem/parallel/comm.hpp"

namespace rodem::parallel {
namespace {

void check_rank(int r, const char* what) {
    if (r != 0) throw std::out_of_range(std::string("Comm::") + what + ": rank " + std::to_string(r) + " of 1");
}

}  // namespace

Comm::Comm() = default;

Comm& Comm::world() {
    static Comm comm;
    return comm;
}

double Comm::max(double value) { return value; }
void Comm::max(double*, int) {}
double Comm::min(double value) { return value; }
long Comm::sum(long value) { return value; }
bool Comm::any(bool value) { return value; }
void Comm::sum(long*, int) {}
void Comm::sum(int128*, int) {}
std::pair<double, long> Comm::max_loc(double value, long key) { return {value, key}; }

void Comm::broadcast(std::string&, int from) { check_rank(from, "broadcast"); }

std::vector<std::string> Comm::gather(const std::string& bytes, int to) {
    check_rank(to, "gather");
    return {bytes};
}

std::vector<std::string> Comm::all_gather(const std::string& bytes) { return {bytes}; }

bool Comm::launched() { return false; }

void Comm::exchange_with(const std::vector<int>& sinks, const std::vector<std::string>& out,
                         const std::vector<int>& sources, std::vector<std::string>& in) {
    for (int r : sinks) check_rank(r, "exchange_with");
    for (int r : sources) check_rank(r, "exchange_with");
    if (!sources.empty()) in[0] = out[0];  // (only itself, which sends when it receives)
}

std::vector<Comm::Message> Comm::exchange(const std::vector<Message>& out) {
    for (const auto& m : out) check_rank(m.first, "exchange");
    return out;
}

void Comm::barrier() {}

void Comm::abort(int exit_code) {
    std::fflush(nullptr);
    std::exit(exit_code);
}

const char* Comm::features() { return ""; }

}  // namespace rodem::parallel
