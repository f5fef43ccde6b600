// SPDX-License-Identifier: MIT
// The Python module `rodem` (docs/python.md): scenes from TOML files or dicts, validated as the
// command line validates them; a Simulation stepped from Python with the state as NumPy arrays;
// the command line's writers and checkpoints.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdlib>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "py_scene.hpp"
#include "py_sim.hpp"
#include "rodem/io/output.hpp"
#include "rodem/solver.hpp"

namespace py = pybind11;
using rodem::python::PyScene;
using rodem::python::SimBase;

namespace {

std::string path_of(const py::object& p) { return py::str(py::module_::import("os").attr("fspath")(p)); }

/// sim.run(): steps to `until` [s] (default: the scene's duration), calling callback(sim) every
/// `every` [s] of simulated time and at the end; a callback returning False stops the run.
void run(const py::object& self, const py::object& until, const py::object& every, const py::object& callback) {
    auto& s = self.cast<SimBase&>();
    const double t_end = until.is_none() ? s.scene().scene.simulation.duration : until.cast<double>();
    const long target = s.steps_at(t_end);
    const long chunk = every.is_none() ? 0 : std::max(1L, std::lround(every.cast<double>() / s.dt()));
    while (s.steps() < target) {
        const long next = chunk > 0 ? std::min(target, (s.steps() / chunk + 1) * chunk) : target;
        s.advance(next);
        if (!callback.is_none()) {
            const py::object r = callback(self);
            if (py::isinstance<py::bool_>(r) && !r.cast<bool>()) break;
        }
    }
}

/// sim.save(): the checkpoint, and beside it PATH.scene.json, the scene it belongs to (its TOML
/// text, file name and overrides), which Simulation.load(PATH) reads when no scene is given.
void save(const SimBase& s, const py::object& path) {
    const std::string p = path_of(path);
    s.save(p);
    py::dict d;
    d["file"] = s.scene().file, d["toml"] = s.scene().text, d["overrides"] = s.scene().overrides;
    const std::string json = py::str(py::module_::import("json").attr("dumps")(d));
    rodem::write_file_atomic(p + ".scene.json", json + "\n");
}

PyScene saved_scene(const std::string& path) {
    const std::string side = path + ".scene.json";
    const py::object os_path = py::module_::import("os").attr("path");
    if (!os_path.attr("isfile")(side).cast<bool>())
        throw rodem::SceneError(path + ": no scene given and no " + side +
                                " (Simulation.save writes it): pass the checkpoint's scene");
    const py::object d = py::module_::import("json").attr("loads")(
        py::module_::import("pathlib").attr("Path")(side).attr("read_text")());
    return PyScene::load(d["toml"].cast<std::string>(), d["file"].cast<std::string>(),
                         d["overrides"].cast<std::vector<std::string>>());
}

void bind_scene(py::module_& m) {
    py::class_<PyScene>(m, "Scene", "A validated scene (rodem.load_scene, or tables as dicts).")
        .def(py::init([](const py::object& tables, const py::object& overrides, const py::kwargs& kw) {
                 py::dict d;
                 if (!tables.is_none()) d = tables.cast<py::dict>();
                 for (const auto& [k, v] : kw) d[k] = v;
                 return rodem::python::to_scene(d, overrides);
             }),
             py::arg("tables") = py::none(), py::kw_only(), py::arg("overrides") = py::none(),
             "Scene({'simulation': {...}, 'material': [...], 'rod': [...]}) or Scene(simulation={...}, ...): "
             "the TOML tables as dicts (keys as in docs/scenes.md)")
        .def_property_readonly("dimension", [](const PyScene& s) { return s.scene.simulation.dimension; })
        .def_property_readonly("duration", [](const PyScene& s) { return s.scene.simulation.duration; })
        .def_property_readonly("toml", [](const PyScene& s) { return s.text; }, "the TOML text it was loaded from")
        .def_property_readonly("file", [](const PyScene& s) { return s.file; })
        .def_property_readonly("overrides", [](const PyScene& s) { return s.overrides; })
        .def("with_overrides", [](const PyScene& s, const py::dict& ov) { return rodem::python::to_scene(py::cast(s), ov); },
             "the same scene with more overrides")
        .def("__repr__", [](const PyScene& s) {
            return "<rodem.Scene " + s.file + ", " + std::to_string(s.scene.simulation.dimension) + "D, " +
                   std::to_string(s.scene.rods.size()) + " rods>";
        });
    m.def("to_toml", [](const py::dict& tables) { return rodem::python::toml_text(tables); }, py::arg("tables"),
          "the TOML text that Scene(tables) loads (the lines its messages refer to)");
    m.def("load_scene", [](const py::object& path, const py::object& overrides) { return rodem::python::to_scene(path, overrides); },
          py::arg("path"), py::arg("overrides") = py::none(),
          "reads a TOML scene; overrides {'simulation.duration': 0.1} as `rodem run --set`");
}

void bind_views(py::class_<SimBase>& c) {
    const char* fields[] = {"positions", "velocities", "axes", "angular_velocities", "angular_momenta", "forces",
                            "torques", "masses", "inertias", "ids", "sphere_positions", "sphere_radii",
                            "sphere_bodies"};
    for (const char* f : fields) {
        const std::string name = f;
        c.def_property_readonly(
            f, [name](const py::object& self) { return self.cast<SimBase&>().view(name, self); },
            "read-only view in storage order (docs/python.md, Arrays)");
    }
    c.def("set_positions", [](SimBase& s, const py::array_t<double>& v) { s.set_field("positions", v); }, py::arg("x"));
    c.def("set_velocities", [](SimBase& s, const py::array_t<double>& v) { s.set_field("velocities", v); }, py::arg("v"));
}

void bind_simulation(py::module_& m) {
    py::class_<SimBase> c(m, "Simulation", "A scene's solver and run loop, 2D or 3D by the scene.");
    c.def(py::init([](const py::object& scene, bool force, const py::object& out_dir, bool overwrite,
                      bool allow_unstable) {
              PyScene s = rodem::python::to_scene(scene, py::none());
              s.scene.allow_unstable = allow_unstable;
              return rodem::python::make_simulation(std::move(s), force, "", out_dir.is_none() ? "" : path_of(out_dir),
                                                overwrite);
          }),
          py::arg("scene"), py::kw_only(), py::arg("force") = false, py::arg("out_dir") = py::none(),
          py::arg("overwrite") = false, py::arg("allow_unstable") = false)
        .def_static(
            "load",
            [](const py::object& path, const py::object& scene, const py::object& out_dir, bool allow_unstable,
               bool force) {
                PyScene s = scene.is_none() ? saved_scene(path_of(path)) : rodem::python::to_scene(scene, py::none());
                s.scene.allow_unstable = allow_unstable;
                return rodem::python::make_simulation(std::move(s), force, path_of(path),
                                                  out_dir.is_none() ? "" : path_of(out_dir), false);
            },
            py::arg("path"), py::arg("scene") = py::none(), py::kw_only(), py::arg("out_dir") = py::none(),
            py::arg("allow_unstable") = false, py::arg("force") = false,
            "continues from a checkpoint (sim.save, or rodem run's checkpoints/ with the scene given)")
        .def_property_readonly("dimension", &SimBase::dimension)
        .def_property_readonly("time", &SimBase::time)
        .def_property_readonly("dt", &SimBase::dt)
        .def_property_readonly("steps", &SimBase::steps)
        .def_property_readonly("n_bodies", &SimBase::n_bodies)
        .def("steps_at", &SimBase::steps_at, py::arg("t"), "the step of time t [s], as rodem run counts them")
        .def_property_readonly("scene", &SimBase::scene)
        .def("step", [](SimBase& s, long n) { s.advance(s.steps() + std::max(0L, n)); }, py::arg("n") = 1)
        .def("run", &run, py::arg("until") = py::none(), py::arg("every") = py::none(), py::arg("callback") = py::none())
        .def("save", &save, py::arg("path"), "the checkpoint, and its scene in PATH.scene.json")
        .def("add_rod", [](SimBase& s, const py::kwargs& kw) { return s.add_rod(kw); },
             "adds a rod (keys of a [[rod]] table); returns its id")
        .def("remove_bodies", &SimBase::remove_bodies, py::arg("ids"))
        .def_property("record_contacts", &SimBase::record_contacts, &SimBase::set_record_contacts,
                      "whether the force passes list their contacts for contacts() (off by default: a cost)")
        .def("contacts", &SimBase::contacts,
             "the contacts that pushed in the last force pass (record_contacts on), as arrays")
        .def("kinetic_energy", &SimBase::kinetic_energy)
        .def("linear_momentum", &SimBase::linear_momentum)
        .def("angular_momentum", &SimBase::angular_momentum)
        .def("write_vtk", [](SimBase& s, const py::object& d) { s.write_vtk(path_of(d)); }, py::arg("dir"))
        .def("write_state", [](const SimBase& s, const py::object& p) { s.write_state(path_of(p)); }, py::arg("path"))
        .def_property_readonly("counters", &SimBase::counters)
        .def_property_readonly("discharge", &SimBase::series)
        .def("finish", &SimBase::finish_outputs, py::arg("wall_seconds") = 0.0,
             "writes the end-of-run files of rodem run into out_dir");
    bind_views(c);
}

}  // namespace

PYBIND11_MODULE(rodem, m) {
    m.doc() = "rodem: DEM of superposed rigid rods (docs/python.md)";
    py::register_exception<rodem::SceneError>(m, "SceneError", PyExc_ValueError);
    py::register_exception<rodem::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
    bind_scene(m);
    bind_simulation(m);
#ifdef _OPENMP
    // One thread unless asked, as rodem run (results are bit-identical for any count).
    if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
#endif
    m.def(
        "set_threads",
        [](int n) {
            if (n < 1) throw py::value_error("set_threads: n must be >= 1");
#ifdef _OPENMP
            omp_set_num_threads(n);
#endif
        },
        py::arg("n"), "OpenMP threads of the force pass (default: OMP_NUM_THREADS if set, else 1)");
}
