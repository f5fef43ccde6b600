// SPDX-License-Identifier: MIT
// Output files written whole: content goes to a temporary file beside the target, which is renamed
// over it once complete, so a reader (or a crash) never sees a half-written file.
#pragma once
#include <cstdio>
#include <filesystem>
#include <string>

#include "rodem/bodies.hpp"

namespace rodem {

/// A file being written; it appears under its name only on commit().
class AtomicFile {
  public:
    explicit AtomicFile(std::filesystem::path target);
    ~AtomicFile();  ///< without commit() the temporary is removed
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    void write(std::string_view text);
    void commit();
    const std::filesystem::path& target() const { return target_; }

  private:
    std::filesystem::path target_, tmp_;
    std::FILE* f_ = nullptr;
};

void write_file_atomic(const std::filesystem::path& target, std::string_view text);

/// Header of final_state.csv; bodies.csv has a leading `t,`.
inline constexpr const char* body_columns = "id,x,y,z,vx,vy,vz,wx,wy,wz,ax,ay,az";

/// One row per body (2D: z, vz, wx, wy, az are 0 and wz is the angular velocity), exact to the
/// last bit (17 significant digits).
template <int Dim>
std::string body_rows(const Bodies<Dim>& b, const std::string& prefix);

}  // namespace rodem
