// SPDX-License-Identifier: MIT
// Checkpoint files that verify themselves. A file is a 32-byte header and a payload:
//
//   bytes  0-7   magic "RODEMCKP"
//          8-11  format version (uint32, little-endian as written by this machine)
//         12-15  dimension (2 or 3)
//         16-23  payload size in bytes (uint64)
//         24-27  CRC-32 (zlib) of the payload
//         28-31  CRC-32 of bytes 0-27
//
// A file that is not whole, not this format, of the other dimension or whose checksums do not
// match is refused before any of it is used. check_state() then bounds-checks every count and
// index of the solver's state bytes, so that a payload with a valid checksum but inconsistent
// contents (a hand-made file) is refused too instead of reaching the solver.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

namespace rodem {

inline constexpr std::uint32_t checkpoint_format = 3;
/// Largest checkpoint file read [bytes]: far beyond any scene's state, small enough to hold.
inline constexpr std::uint64_t checkpoint_max_bytes = std::uint64_t{1} << 36;

std::uint32_t crc32_of(std::string_view bytes, std::uint32_t crc = 0);

/// The file's bytes: header + payload.
std::string seal_checkpoint(int dim, std::string_view payload);

/// The payload of a sealed checkpoint, or throws SceneError `path: problem`.
std::string unseal_checkpoint(std::string_view file, int dim, const std::string& path);

/// Reads and unseals the checkpoint file at `path` (a regular file no larger than
/// checkpoint_max_bytes); throws SceneError `path: problem`.
std::string read_checkpoint(const std::string& path, int dim);

/// What check_state() learns of a consistent solver state.
struct StateFacts {
    double time = 0.0, dt = 0.0;
    double gravity[3] = {0.0, 0.0, 0.0};
    long steps = 0;
    long n_bodies = 0, n_spheres = 0;
};

/// Checks the solver's state bytes (Solver::save_state()) of dimension Dim against a scene of
/// n_materials materials and n_walls walls: every array's length, every index in range, the
/// sphere ranges of the bodies, finite times. Returns "" when consistent, else the problem.
template <int Dim>
std::string check_state(std::string_view bytes, int n_materials, int n_walls, StateFacts& facts);

}  // namespace rodem
