// SPDX-License-Identifier: MIT
// The scene loader's internals (scene_toml.cpp, scene_tables.cpp): a Reader for one TOML
// table, which checks the type and range of each key it reads and reports what it did not read as
// unknown, and the readers of the scene's tables.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>
#include <toml++/toml.h>

#include "rodem/scene/scene.hpp"
#include "rodem/scene/scene_toml.hpp"

namespace rodem::scene_detail {

/// A number node as a double: integers too, also those beyond 2^53 that toml++ will not convert
/// exactly (value<double>() is empty for them).
inline double as_double(const toml::node& n) {
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    return n.as_floating_point()->get();
}

inline int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

/// Reads the keys of one table, remembering which it used, so what is left is unknown.
class Reader {
  public:
    Reader(const Scene& scene, const toml::table& t, std::string_view table, std::string prefix)
        : scene_(scene), t_(t), table_(table), prefix_(std::move(prefix)) {}

    int line() const { return line_of(t_); }
    std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
    [[noreturn]] void fail(const std::string& k, const std::string& problem) const {
        const toml::node* n = t_.get(k);
        scene_.fail(n ? line_of(*n) : line(), key(k), problem);
    }
    bool has(const std::string& k) const { return t_.contains(checked(k)); }
    /// Whether k has been read already.
    bool used(const std::string& k) const { return used_.count(k) > 0; }
    int line(const std::string& k) const {
        const toml::node* n = t_.get(k);
        return n ? line_of(*n) : line();
    }

    const toml::node* node(const std::string& k) {
        used_.insert(checked(k));
        return t_.get(k);
    }

    double number(const std::string& k, std::optional<double> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_number()) fail(k, "expected a number");
        const double v = as_double(*n);
        if (!std::isfinite(v)) fail(k, "must be finite");
        return v;
    }
    double positive(const std::string& k, std::optional<double> def = {}) {
        const double v = number(k, def);
        if (!(v > 0.0)) fail(k, fmt::format("must be > 0 (got {})", v));
        return v;
    }
    double non_negative(const std::string& k, std::optional<double> def = {}) {
        const double v = number(k, def);
        if (v < 0.0) fail(k, fmt::format("must be >= 0 (got {})", v));
        return v;
    }
    long integer(const std::string& k, std::optional<long> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_integer()) fail(k, "expected an integer");
        return n->value<int64_t>().value();
    }
    bool boolean(const std::string& k, bool def) {
        const toml::node* n = node(k);
        if (!n) return def;
        if (!n->is_boolean()) fail(k, "expected true or false");
        return n->value<bool>().value();
    }
    std::string string(const std::string& k, std::optional<std::string> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        if (!n->is_string()) fail(k, "expected a string");
        return n->value<std::string>().value();
    }
    std::string choice(const std::string& k, std::initializer_list<const char*> options,
                       std::optional<std::string> def = {}) {
        const std::string v = string(k, def);
        std::string list;
        for (const char* o : options) {
            if (v == o) return v;
            list += (list.empty() ? "\"" : ", \"") + std::string(o) + "\"";
        }
        fail(k, fmt::format("\"{}\" is not one of {}", v, list));
    }
    /// A vector of exactly dim numbers.
    Vec3 vector(const std::string& k, int dim, std::optional<Vec3> def = {}) {
        const toml::node* n = node(k);
        if (!n) {
            if (def) return *def;
            fail(k, "missing (required)");
        }
        return as_vector(*n, k, dim);
    }
    Vec3 as_vector(const toml::node& n, const std::string& k, int dim) const {
        const toml::array* a = n.as_array();
        if (!a) fail(k, fmt::format("expected an array of {} numbers", dim));
        if (static_cast<int>(a->size()) != dim)
            fail(k, fmt::format("expected {} components for dimension {} (got {})", dim, dim, a->size()));
        Vec3 v{0, 0, 0};
        for (int i = 0; i < dim; ++i) {
            const toml::node& e = *a->get(i);
            if (!e.is_number()) fail(k, "components must be numbers");
            v[i] = as_double(e);
            if (!std::isfinite(v[i])) fail(k, "components must be finite");
        }
        return v;
    }

    /// Every key not read is unknown.
    void finish() const {
        for (auto&& [k, v] : t_) {
            const std::string name(k.str());
            if (!used_.count(name))
                scene_.fail(line_of(v), key(name), "unknown key");
        }
    }

  private:
    const Scene& scene_;
    const toml::table& t_;
    std::string_view table_;
    std::string prefix_;

    /// A key the loader reads must be in the key table: otherwise the loader would accept a key
    /// that docs/scenes.md does not list (a programming error, caught by the tests).
    const std::string& checked(const std::string& k) const {
        if (!is_scene_key(table_, k))
            throw std::logic_error(fmt::format("scene key table lacks [{}] {}", table_, k));
        return k;
    }
    std::set<std::string> used_;
};

/// The readers of a scene's tables, in the order the loader calls them (each fills its part of s,
/// or throws SceneError at the offending line).
void read_simulation(Scene& s, const toml::table& t);
void read_output(Scene& s, const toml::table& t);
void read_materials(Scene& s, const std::vector<const toml::table*>& tables);
void read_rods(Scene& s, const std::vector<const toml::table*>& tables);
void read_sources(Scene& s, const std::vector<const toml::table*>& tables);
void read_walls(Scene& s, const std::vector<const toml::table*>& tables);
/// --scale: more rods, same shapes (the container stretched about the origin).
void apply_scale(Scene& s);

}  // namespace rodem::scene_detail
