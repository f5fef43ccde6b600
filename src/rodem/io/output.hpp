// SPDX-License-Identifier: MIT
// Output files written whole: content goes to a temporary file beside the target, which is renamed
// over it once complete, so a reader (or a crash) never sees a half-written file. A failed write
// throws std::system_error (the reason errno gave) and leaves no temporary behind.
#pragma once
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "rodem/bodies.hpp"
#include "rodem/periodic.hpp"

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

/// A time series (bodies.csv) while a run writes it: TARGET.partial, appended to, made durable
/// at every checkpoint (which records its length and CRC-32) and renamed to TARGET at the end.
/// A restart truncates it to the checkpoint's length, so it continues the interrupted file.
class SeriesFile {
  public:
    explicit SeriesFile(std::filesystem::path target);
    /// Starts a new series (empty).
    void create();
    /// The series of a checkpoint: the first `bytes` bytes (CRC-32 `crc`) of the first of
    /// `sources` (files) that holds them become TARGET.partial; false if none does.
    bool resume(const std::vector<std::filesystem::path>& sources, std::uint64_t bytes, std::uint32_t crc);
    ~SeriesFile();
    SeriesFile(const SeriesFile&) = delete;
    SeriesFile& operator=(const SeriesFile&) = delete;
    void write(std::string_view text);
    void sync();  ///< durable up to here
    void commit();
    std::uint64_t bytes() const { return bytes_; }
    std::uint32_t crc() const { return crc_; }
    std::filesystem::path partial() const;

  private:
    std::filesystem::path target_;
    std::FILE* f_ = nullptr;
    std::uint64_t bytes_ = 0;
    std::uint32_t crc_ = 0;
};

/// Header of final_state.csv; bodies.csv has a leading `t,`.
inline constexpr const char* body_columns = "id,x,y,z,vx,vy,vz,wx,wy,wz,ax,ay,az";

/// One row per body (2D: z, vz, wx, wy, az are 0 and wz is the angular velocity), exact to the
/// last bit (17 significant digits).
template <int Dim>
std::string body_rows(const Bodies<Dim>& b, const std::string& prefix);

/// The columns a periodic box adds to bodies.csv: the unwrapped centre (Periodic::unwrapped of
/// the wrap counts).
inline constexpr const char* unwrapped_columns = ",xu,yu,zu";
/// Rows of a periodic box: centres wrapped into the box (between neighbour builds a body may
/// be up to its half skin out), and with `unwrapped` the unwrapped centre after them.
template <int Dim>
std::string body_rows(const Bodies<Dim>& b, const std::string& prefix, const Periodic<Dim>& box,
                      const std::vector<typename Space<Dim>::Vec>& unwrap, bool unwrapped);

}  // namespace rodem
