// SPDX-License-Identifier: MIT
#include "rodem/io/out_dir.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <set>
#include <system_error>

#include "rodem/scene/scene.hpp"

namespace fs = std::filesystem;

namespace rodem {
namespace {

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const char* p) {
    const std::size_t n = std::strlen(p);
    return s.size() >= n && s.compare(s.size() - n, n, p) == 0;
}

/// Whether `name` in subdirectory `sub` ("" for the top) is one of this program's files, and
/// whether it is a temporary.
bool own(const std::string& sub, std::string name, bool& temporary) {
    temporary = false;
    if (const auto t = name.find(".tmp."); t != std::string::npos) name = name.substr(0, t), temporary = true;
    if (sub.empty()) {
        static const std::set<std::string> top = {"final_state.csv", "summary.json", "walls.csv", "bodies.csv",
                                                  "bodies.csv.partial", "discharge.csv", "orientation.csv", "rods.pvd"};
        return top.count(name) > 0;
    }
    if (sub == "vtk") return starts_with(name, "frame_") && ends_with(name, ".vtp");
    if (sub == "snapshots") return starts_with(name, "rods_t") && ends_with(name, ".csv");
    if (sub == "checkpoints") return ends_with(name, ".ckpt");
    return false;
}

[[noreturn]] void bad(const fs::path& dir, const std::string& why) { throw SceneError(dir.string() + ": " + why); }

std::vector<fs::path> list(const fs::path& dir, bool temporaries_only) {
    std::vector<fs::path> found;
    std::error_code ec;
    for (const char* sub : {"", "vtk", "snapshots", "checkpoints"}) {
        const fs::path d = dir / sub;
        if (!fs::is_directory(d, ec)) continue;
        for (const auto& e : fs::directory_iterator(d, ec)) {
            bool temporary = false;
            if (e.is_regular_file(ec) && own(sub, e.path().filename().string(), temporary) &&
                (temporary || !temporaries_only))
                found.push_back(fs::path(sub) / e.path().filename());
        }
    }
    return found;
}

}  // namespace

std::vector<fs::path> own_files(const fs::path& dir) { return list(dir, false); }

void check_out_dir(const fs::path& dir, bool fresh, bool overwrite) {
    if (dir.empty()) throw SceneError("--out: the output directory must not be empty");
    std::error_code ec;
    const auto st = fs::status(dir, ec);
    if (fs::exists(st)) {
        if (!fs::is_directory(st)) bad(dir, "not a directory");
        if (::access(dir.c_str(), W_OK | X_OK) != 0) bad(dir, fmt::format("not writable ({})", std::strerror(errno)));
    } else {
        // The nearest existing ancestor must be a writable directory (the missing ones are made,
        // as mkdir -p makes them; a relative path ends at the working directory).
        fs::path p = dir;
        do {
            p = p.has_parent_path() && p.parent_path() != p ? p.parent_path() : fs::path(".");
        } while (!fs::exists(p, ec) && p != ".");
        if (!fs::is_directory(p, ec)) bad(dir, fmt::format("cannot be created: {} is not a directory", p.string()));
        if (::access(p.c_str(), W_OK | X_OK) != 0)
            bad(dir, fmt::format("cannot be created in {} ({})", p.string(), std::strerror(errno)));
    }
    if (!fresh || overwrite) return;
    const auto found = own_files(dir);
    if (!found.empty())
        bad(dir, fmt::format("holds the outputs of another run ({} files, e.g. {}); use --overwrite to replace them, "
                             "or --restart to continue that run",
                             found.size(), found.front().string()));
}

void make_out_dir(const fs::path& dir, bool fresh) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) bad(dir, "cannot be created: " + (ec ? ec.message() : std::string("not a directory")));
    for (const auto& f : list(dir, !fresh)) {
        if (!fresh && f == "bodies.csv.partial") continue;  // the restart continues it
        fs::remove(dir / f, ec);
        if (ec) bad(dir / f, "cannot be removed: " + ec.message());
    }
}

}  // namespace rodem
