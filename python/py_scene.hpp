// SPDX-License-Identifier: MIT
// Scenes for the Python module: a validated Scene with the TOML text and overrides it was loaded
// from. A scene given as Python dicts is turned into TOML text (toml++) and loaded by the same
// loader as a file, with `<python>` as its file name: its messages' line numbers are those of
// that text (Scene.toml).
#pragma once
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "rodem/scene/scene.hpp"

namespace rodem::python {

struct PyScene {
    Scene scene;
    std::string text;                    ///< the TOML the scene was loaded from
    std::string file;                    ///< its file name in messages
    std::vector<std::string> overrides;  ///< `key=value`, as `rodem run --set`

    /// Loads `text` with the overrides; SceneError as `rodem run` prints it (overrides named).
    static PyScene load(std::string text, std::string file, std::vector<std::string> overrides);
    /// The same scene with `extra` TOML appended (add_rod): the loader checks it whole.
    PyScene with_text(const std::string& extra) const { return load(text + extra, file, overrides); }
};

/// TOML text of a dict of tables (`{"simulation": {...}, "rod": [{...}, ...]}`).
std::string toml_text(const pybind11::dict& tables);
/// `key=value` overrides from a dict `{"simulation.duration": 0.1}` (values as TOML).
std::vector<std::string> override_list(const pybind11::object& overrides);
/// A scene from a path (str or os.PathLike), a dict of tables, or a PyScene, with overrides.
PyScene to_scene(const pybind11::object& scene, const pybind11::object& overrides);

}  // namespace rodem::python
