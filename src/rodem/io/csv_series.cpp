// SPDX-License-Identifier: MIT
#include "rodem/io/csv_series.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "rodem/io/output.hpp"

namespace rodem {

CsvSeries::CsvSeries(std::filesystem::path file, std::string header, long every,
                     const std::vector<std::filesystem::path>& earlier, double t_restart)
    : file_(std::move(file)), header_(std::move(header)), every_(every) {
    if (every_ <= 0) return;
    const auto found =
        std::find_if(earlier.begin(), earlier.end(), [](const auto& f) { return std::filesystem::is_regular_file(f); });
    if (found == earlier.end()) return;
    std::ifstream in(*found);
    std::string line;
    if (!std::getline(in, line)) return;  // (no header: nothing to keep)
    while (std::getline(in, line)) {
        std::istringstream row(line);
        double t = 0.0;
        char comma = 0;
        // Rows up to the checkpoint's time (written to 9 digits: a relative tolerance).
        if (!(row >> t >> comma) || t > t_restart * (1.0 + 1e-8) + 1e-300) break;
        rows_ += line + "\n";
    }
}

void CsvSeries::write() const {
    if (every_ > 0) write_file_atomic(file_, header_ + rows_);
}

}  // namespace rodem
