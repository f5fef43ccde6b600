// SPDX-License-Identifier: MIT
// A CSV time series of a run (stress.csv, wall_forces.csv): rows kept in memory every `every`
// steps, the file written whole with the other series (at checkpoints and at the end).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace rodem {

class CsvSeries {
  public:
    /// A restart keeps the rows that the first of `earlier` that exists holds up to the
    /// checkpoint's time t_restart [s] (the output directory's file, else that of the run that
    /// wrote the checkpoint).
    CsvSeries(std::filesystem::path file, std::string header, long every,
              const std::vector<std::filesystem::path>& earlier, double t_restart);
    bool due(long step) const { return every_ > 0 && step % every_ == 0; }
    void add(const std::string& rows) { rows_ += rows; }
    void write() const;

  private:
    std::filesystem::path file_;
    std::string header_;
    long every_;
    std::string rows_;
};

}  // namespace rodem
