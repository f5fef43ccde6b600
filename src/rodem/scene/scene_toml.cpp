// SPDX-License-Identifier: MIT
// Loading a scene: the TOML text parsed, the --set overrides applied, then each table read and
// checked in turn (scene_tables.cpp, against the key table of scene_keys.cpp).
#include "rodem/scene/scene_toml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <toml++/toml.h>

#include "rodem/scene/scene_box.hpp"
#include "rodem/scene/detail/scene_reader.hpp"

namespace rodem {
namespace {

using scene_detail::line_of;

void apply_override(toml::table& root, const std::string& ov) {
    const auto eq = ov.find('=');
    if (eq == std::string::npos || eq == 0)
        throw SceneError(fmt::format("--set {}: expected key=value", ov));
    const std::string key = ov.substr(0, eq);
    if (ov.find_first_of("\n\r") != std::string::npos)
        throw SceneError(fmt::format("--set {}: the value must be on one line", key));
    toml::table value_table;
    try {
        value_table = toml::parse("v = " + ov.substr(eq + 1));
    } catch (const toml::parse_error& e) {
        throw SceneError(fmt::format("--set {}: the value is not TOML: {}", ov, e.description()));
    }
    if (value_table.size() != 1) throw SceneError(fmt::format("--set {}: expected one TOML value", ov));
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    toml::table* t = &root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        toml::node* n = t->get(parts[i]);
        if (n && n->is_array()) {  // array of tables: the next part is the index
            toml::array& arr = *n->as_array();
            std::size_t idx = 0;
            try {
                idx = std::stoul(parts[++i]);
            } catch (...) {
                throw SceneError(fmt::format("--set {}: expected an index after {}", ov, parts[i - 1]));
            }
            if (i + 1 >= parts.size() || idx >= arr.size() || !arr.get(idx)->is_table())
                throw SceneError(fmt::format("--set {}: no such table", ov));
            t = arr.get(idx)->as_table();
        } else {
            const std::string& next = parts[i + 1];
            if (!n && i + 2 < parts.size() && !next.empty() && std::all_of(next.begin(), next.end(), ::isdigit))
                throw SceneError(fmt::format("--set {}: the scene has no [[{}]] tables", ov, parts[i]));
            if (!n) n = t->insert(parts[i], toml::table{}).first->second.as_table();
            if (!n->is_table()) throw SceneError(fmt::format("--set {}: {} is not a table", ov, parts[i]));
            t = n->as_table();
        }
    }
    t->insert_or_assign(parts.back(), *value_table.get("v"));
}

/// The table `name` of the file (nullptr when absent).
const toml::table* table_of(const Scene& s, const toml::table& root, const char* name) {
    const toml::node* n = root.get(name);
    if (!n) return nullptr;
    if (!n->is_table()) s.fail(line_of(*n), name, "expected a table [" + std::string(name) + "]");
    return n->as_table();
}

/// The array of tables `name` of the file (empty when absent).
std::vector<const toml::table*> tables_of(const Scene& s, const toml::table& root, const char* name) {
    std::vector<const toml::table*> out;
    const toml::node* n = root.get(name);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables()) s.fail(line_of(*n), name, "expected [[" + std::string(name) + "]] tables");
    for (const auto& e : *a) out.push_back(e.as_table());
    return out;
}

Scene parse(const toml::table& root, const std::string& path) {
    using namespace scene_detail;
    Scene s;
    s.path = path;
    for (auto&& [k, v] : root) {
        bool known = false;
        for (const auto& key : scene_keys()) known = known || key.table == k.str();
        if (!known) s.fail(line_of(v), std::string(k.str()), "unknown table or key");
    }
    const toml::table* sim_t = table_of(s, root, "simulation");
    if (!sim_t) s.fail(0, "simulation", "missing [simulation] table");  // (no line: override_message)
    read_simulation(s, *sim_t);
    if (const toml::table* out_t = table_of(s, root, "output")) read_output(s, *out_t);
    read_materials(s, tables_of(s, root, "material"));
    read_rods(s, tables_of(s, root, "rod"));
    read_sources(s, tables_of(s, root, "source"));
    read_walls(s, tables_of(s, root, "wall"));
    if (s.rods.empty() && s.sources.empty()) s.fail(0, "rod", "the scene has no [[rod]] and no [[source]]");
    if (std::isinf(s.output.outlet_height)) s.output.outlet_height = s.simulation.sink;
    check_box(s);
    apply_scale(s);
    for (const auto& src : s.sources) {
        RodSpec rod = src.rod;
        for (int a = 0; a < 3; ++a) rod.position[a] = 0.5 * (src.region_min[a] + src.region_max[a]);
        rod.axis = src.axis;
        s.expected_rods.push_back(rod);
    }
    return s;
}

Scene load(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
    toml::table root;
    try {
        root = toml::parse(text, path);
    } catch (const toml::parse_error& e) {
        throw SceneError(fmt::format("{}:{}: {}", path, e.source().begin.line, e.description()));
    }
    for (const auto& ov : overrides) apply_override(root, ov);
    return parse(root, path);
}

}  // namespace

Scene load_scene_from_string(const std::string& text, const std::string& path,
                             const std::vector<std::string>& overrides) {
    return load(text, path, overrides);
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st))
        throw SceneError(fmt::format("{}: cannot open the scene file: {}", path, ec ? ec.message() : "no such file"));
    if (!std::filesystem::is_regular_file(st)) throw SceneError(fmt::format("{}: not a regular file", path));
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > scene_max_bytes)
        throw SceneError(fmt::format("{}: {} bytes: larger than a scene may be ({} MiB)", path, size, scene_max_bytes >> 20));
    errno = 0;
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw SceneError(fmt::format("{}: cannot open the scene file: {}", path,
                                     std::strerror(errno ? errno : EIO)));
    std::string text(static_cast<std::size_t>(ec ? 0 : size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (static_cast<std::size_t>(in.gcount()) != text.size() || in.peek() != std::char_traits<char>::eof())
        throw SceneError(fmt::format("{}: cannot read the scene file (it changed while read)", path));
    return load(text, path, overrides);
}

std::string override_message(const std::string& message, const std::string& path,
                             const std::vector<std::string>& overrides) {
    // path:LINE: key: problem, or path: key: problem (no line)
    if (message.compare(0, path.size() + 1, path + ":") != 0) return message;
    const std::size_t at = path.size() + 1;
    std::size_t end = at;
    while (end < message.size() && std::isdigit(static_cast<unsigned char>(message[end]))) ++end;
    bool no_line = true;
    std::string rest;
    if (end > at && message.compare(end, 2, ": ") == 0)
        no_line = message.compare(at, end - at, "0") == 0, rest = message.substr(end + 2);
    else if (end == at && message.compare(at, 1, " ") == 0)
        rest = message.substr(at + 1);
    else
        return message;
    const std::string key = rest.substr(0, rest.find(": "));
    // The last override of a key is the one that holds.
    for (auto ov = overrides.rbegin(); ov != overrides.rend(); ++ov) {
        // material.0.friction is material[0].friction in messages
        std::string named;
        std::stringstream ss(ov->substr(0, ov->find('=')));
        for (std::string part; std::getline(ss, part, '.');)
            named += !part.empty() && std::all_of(part.begin(), part.end(), ::isdigit) ? "[" + part + "]"
                                                                                       : (named.empty() ? "" : ".") + part;
        // The override gave the key (at whatever line the file had it), or made the node.
        if (key == named || key.rfind(named + ".", 0) == 0 || (no_line && named.rfind(key + ".", 0) == 0))
            return "--set " + *ov + ": " + rest;
    }
    if (!no_line) return message;
    // Else an override of the same table (it made the node), or no line at all (a table missing).
    auto table = [](const std::string& k) { return k.substr(0, k.find_first_of(".[=")); };
    for (auto ov = overrides.rbegin(); ov != overrides.rend(); ++ov)
        if (table(*ov) == table(key)) return "--set " + *ov + ": " + rest;
    return path + ": " + rest;
}

}  // namespace rodem
