// SPDX-License-Identifier: MIT
// Shared helpers of the benchmark programs: wall clock, key=value arguments, CSV rows.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <malloc.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "rodem/io/output.hpp"
#include "rodem/team.hpp"

namespace rodem::bench {

/// The median of a sample (the benchmarks' statistic on a shared machine); NaN when empty.
inline double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The OpenMP thread count for the next runs (no-op without OpenMP).
inline void set_threads(int n) {
#ifdef _OPENMP
    omp_set_num_threads(n);
#else
    (void)n;
#endif
}

inline double now_s() {
    using C = std::chrono::steady_clock;
    return std::chrono::duration<double>(C::now().time_since_epoch()).count();
}

/// Resident memory of this process now [bytes] (/proc/self/statm), once the heap's free memory
/// has been handed back to the system (malloc_trim): about what the live objects hold.
inline double resident_bytes() {
    malloc_trim(0);
    std::ifstream f("/proc/self/statm");
    long pages = 0, resident = 0;
    f >> pages >> resident;
    return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

inline int threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
}

/// `key=value` command-line arguments with defaults.
struct Args {
    std::map<std::string, std::string> kv;
    Args(int argc, char** argv) {
        // The benchmarks time the thread counts they name: no run-time team sizing.
        TeamGovernor::adaptive_by_default = false;
        for (int i = 1; i < argc; ++i) {
            std::string a = argv[i];
            const auto eq = a.find('=');
            if (eq == std::string::npos) throw std::runtime_error("argument '" + a + "' is not key=value");
            kv[a.substr(0, eq)] = a.substr(eq + 1);
        }
    }
    std::string str(const std::string& k, const std::string& def) const {
        auto it = kv.find(k);
        return it == kv.end() ? def : it->second;
    }
    double num(const std::string& k, double def) const {
        auto it = kv.find(k);
        return it == kv.end() ? def : std::stod(it->second);
    }
    long integer(const std::string& k, long def) const {
        auto it = kv.find(k);
        return it == kv.end() ? def : std::stol(it->second);
    }
};

/// Writes a whole file (rodem's temporary file + rename), its folder made first.
inline void write_whole(const std::string& path, const std::string& text) {
    const std::filesystem::path p(path);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    write_file_atomic(p, text);
}

/// Appends one row to a CSV file, writing the header first when the file is new or empty.
inline void csv_append(const std::string& path, const std::string& header, const std::string& row) {
    if (path.empty()) return;
    const std::filesystem::path p(path);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    const bool fresh = !std::filesystem::exists(p) || std::filesystem::file_size(p) == 0;
    std::ofstream out(p, std::ios::app);
    if (fresh) out << header << '\n';
    out << row << '\n';
}

}  // namespace rodem::bench
