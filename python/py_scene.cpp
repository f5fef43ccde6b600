// SPDX-License-Identifier: MIT
#include "py_scene.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "rodem/scene/scene_toml.hpp"

namespace py = pybind11;

namespace rodem::python {
namespace {

toml::table to_table(const py::dict& d, const std::string& where, int depth);

std::string type_name(const py::handle& v) {
    return py::str(py::type::handle_of(v).attr("__name__")).cast<std::string>();
}

/// One Python value as a TOML node: bool, int, float (also NumPy scalars), str, dict (table), or
/// a sequence (array; of tables when it holds dicts). SceneError for anything else (an integer
/// beyond 64 bits, a string that is not Unicode text, a sequence that holds itself, ...).
std::unique_ptr<toml::node> to_node(const py::handle& v, const std::string& where, int depth) {
    if (depth > 32) throw SceneError(fmt::format("<python>: {}: nested more than 32 deep (a list that holds itself?)", where));
    try {
        if (py::isinstance<py::bool_>(v)) return std::make_unique<toml::value<bool>>(v.cast<bool>());
        if (py::isinstance<py::int_>(v)) {
            int overflow = 0;
            const long long i = PyLong_AsLongLongAndOverflow(v.ptr(), &overflow);
            if (overflow != 0)
                throw SceneError(fmt::format("<python>: {}: the integer {} is out of range (TOML integers have 64 bits)",
                                             where, py::str(v).cast<std::string>()));
            if (i == -1 && PyErr_Occurred()) throw py::error_already_set();
            return std::make_unique<toml::value<int64_t>>(static_cast<int64_t>(i));
        }
        if (py::isinstance<py::float_>(v)) return std::make_unique<toml::value<double>>(v.cast<double>());
        if (py::isinstance<py::str>(v)) return std::make_unique<toml::value<std::string>>(v.cast<std::string>());
        if (py::isinstance<py::dict>(v)) return std::make_unique<toml::table>(to_table(v.cast<py::dict>(), where, depth + 1));
        if (py::hasattr(v, "dtype") && py::hasattr(v, "item") && py::len(v.attr("shape")) == 0)
            return to_node(v.attr("item")(), where, depth + 1);  // a NumPy scalar
        if (!py::isinstance<py::str>(v) && !py::isinstance<py::bytes>(v) &&
            (py::isinstance<py::sequence>(v) || py::hasattr(v, "tolist"))) {
            const py::object seq = py::hasattr(v, "tolist") ? v.attr("tolist")() : py::reinterpret_borrow<py::object>(v);
            auto a = std::make_unique<toml::array>();
            std::size_t k = 0;
            for (const auto& item : seq)
                a->push_back(std::move(*to_node(item, fmt::format("{}[{}]", where, k++), depth + 1)));
            return a;
        }
    } catch (py::error_already_set& e) {
        if (e.matches(PyExc_KeyboardInterrupt) || e.matches(PyExc_MemoryError)) throw;
        throw SceneError(fmt::format("<python>: {}: {}", where, e.what()));
    } catch (const py::cast_error& e) {
        throw SceneError(fmt::format("<python>: {}: a value of type {} cannot be read ({})", where, type_name(v), e.what()));
    }
    throw SceneError(fmt::format("<python>: {}: a value of type {} is not a TOML value (bool, int, float, str, "
                                 "list or dict)",
                                 where, type_name(v)));
}

toml::table to_table(const py::dict& d, const std::string& where, int depth) {
    toml::table t;
    for (const auto& [k, v] : d) {
        if (!py::isinstance<py::str>(k)) throw SceneError(fmt::format("<python>: {}: keys must be strings", where));
        std::string key;
        try {
            key = k.cast<std::string>();
        } catch (py::error_already_set& e) {
            throw SceneError(fmt::format("<python>: {}: a key that is not Unicode text ({})", where, e.what()));
        }
        auto node = to_node(v, where.empty() ? key : where + "." + key, depth);
        t.insert(key, std::move(*node));
    }
    return t;
}

std::string value_text(const py::handle& v, const std::string& key) {
    toml::table t;
    t.insert("v", std::move(*to_node(v, key, 0)));
    std::ostringstream os;
    os << toml::toml_formatter(t, toml::toml_formatter::default_flags & ~toml::format_flags::indentation);
    std::string s = os.str();
    // "v = value" (an inline value), or an array of tables / table written as sections: refuse.
    if (s.rfind("v = ", 0) != 0) throw SceneError(fmt::format("<python>: {}: an override value must be a TOML value", key));
    s = s.substr(4);
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
}

}  // namespace

PyScene PyScene::load(std::string text, std::string file, std::vector<std::string> overrides) {
    PyScene s;
    try {
        s.scene = load_scene_from_string(text, file, overrides);
    } catch (const SceneError& e) {
        throw SceneError(override_message(e.what(), file, overrides));
    }
    s.text = std::move(text), s.file = std::move(file), s.overrides = std::move(overrides);
    return s;
}

std::string toml_text(const py::dict& tables) {
    std::ostringstream os;
    os << toml::toml_formatter(to_table(tables, "", 0));
    return os.str() + "\n";
}

std::vector<std::string> override_list(const py::object& overrides) {
    std::vector<std::string> o;
    if (overrides.is_none()) return o;
    if (!py::isinstance<py::dict>(overrides))
        throw SceneError("overrides: a dict {'key': value} (as `rodem run --set key=value`), not " + type_name(overrides));
    for (const auto& [k, v] : overrides.cast<py::dict>()) {
        const std::string key = py::str(k).cast<std::string>();
        o.push_back(key + "=" + value_text(v, key));
    }
    return o;
}

PyScene to_scene(const py::object& scene, const py::object& overrides) {
    if (py::isinstance<PyScene>(scene)) {
        const auto& s = scene.cast<const PyScene&>();
        if (overrides.is_none() || py::len(overrides) == 0) return s;
        auto ov = s.overrides;
        for (auto& x : override_list(overrides)) ov.push_back(std::move(x));
        return PyScene::load(s.text, s.file, std::move(ov));
    }
    if (py::isinstance<py::dict>(scene)) return PyScene::load(toml_text(scene.cast<py::dict>()), "<python>", override_list(overrides));
    const std::string path = py::str(py::module_::import("os").attr("fspath")(scene)).cast<std::string>();
    // The file read as the command line reads it (size limit, messages), then kept as text.
    const std::vector<std::string> ov = override_list(overrides);
    Scene checked;
    try {
        checked = load_scene(path, ov);
    } catch (const SceneError& e) {
        throw SceneError(override_message(e.what(), path, ov));
    }
    std::ifstream in(path, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    PyScene s;
    s.scene = std::move(checked), s.text = std::move(text), s.file = path, s.overrides = ov;
    return s;
}

}  // namespace rodem::python
