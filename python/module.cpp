// SPDX-License-Identifier: MIT
// The Python module `rodem` (docs/python.md): scenes from TOML files or dicts, validated as the
// command line validates them; a Simulation stepped from Python with the state as NumPy arrays;
// the command line's writers and checkpoints.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>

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

[[noreturn]] void raise_os_error(int code, const std::string& reason, const std::string& path) {
    // OSError(errno, strerror, filename) becomes its subclass (IsADirectoryError, ...) by errno.
    const py::object e = code != 0 ? py::reinterpret_borrow<py::object>(PyExc_OSError)(code, reason, path)
                                   : py::reinterpret_borrow<py::object>(PyExc_OSError)(reason);
    PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(e.ptr())), e.ptr());
    throw py::error_already_set();
}

/// Runs `write` (files of `path`), turning a failure into OSError with its reason. A directory in
/// the way is refused before anything is written (the write would leave its temporary behind).
template <class F>
void write_or_raise(const std::string& path, F&& write) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) raise_os_error(EISDIR, std::strerror(EISDIR), path);
    try {
        write();
    } catch (const std::system_error& e) {  // (std::filesystem::filesystem_error too)
        raise_os_error(e.code().value(), e.what(), path);
    } catch (const rodem::SceneError&) {
        throw;
    } catch (const rodem::SimulationError&) {
        throw;
    } catch (const std::runtime_error& e) {  // io/output.hpp's writers: "cannot write PATH...", "write failed: ..."
        raise_os_error(0, e.what(), path);
    }
}

/// A time [s] or period given to run(): finite, and within the steps a run can count.
double time_arg(const SimBase& s, const py::object& v, const char* name) {
    const double t = v.cast<double>();
    if (!std::isfinite(t) || std::abs(t) / s.dt() > 1e15)
        throw py::value_error(fmt::format("run(): {} = {} s: must be a finite time of at most 1e15 time steps "
                                          "({:.6g} s)", name, t, 1e15 * s.dt()));
    return t;
}

/// sim.run(): steps to `until` [s] (default: the scene's duration), calling callback(sim) every
/// `every` [s] of simulated time and at the end; a callback returning False stops the run.
void run(const py::object& self, const py::object& until, const py::object& every, const py::object& callback) {
    auto& s = self.cast<SimBase&>();
    s.check_not_finished("run()");
    const double t_end = until.is_none() ? s.scene().scene.simulation.duration : time_arg(s, until, "until");
    const long target = s.steps_at(t_end);
    if (!until.is_none() && target < s.steps())
        throw py::value_error(fmt::format("run(): until = {} s is before the current time {} s", t_end, s.time()));
    double period = 0.0;
    if (!every.is_none() && (period = time_arg(s, every, "every")) <= 0.0)
        throw py::value_error(fmt::format("run(): every = {} s: must be > 0", period));
    const long chunk = every.is_none() ? 0 : std::max(1L, std::lround(period / s.dt()));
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
    s.check_not_finished("save()");
    py::dict d;
    d["file"] = s.scene().file, d["toml"] = s.scene().text, d["overrides"] = s.scene().overrides;
    const std::string json = py::str(py::module_::import("json").attr("dumps")(d));
    write_or_raise(p + ".scene.json", [] {});  // (refused before the checkpoint is written)
    write_or_raise(p, [&] { s.save(p); });
    write_or_raise(p + ".scene.json", [&] { rodem::write_file_atomic(p + ".scene.json", json + "\n"); });
}

PyScene saved_scene(const std::string& path) {
    const std::string side = path + ".scene.json";
    const py::object os_path = py::module_::import("os").attr("path");
    if (!os_path.attr("isfile")(side).cast<bool>())
        throw rodem::SceneError(path + ": no scene given and no " + side +
                                " (Simulation.save writes it): pass the checkpoint's scene");
    std::string toml, file;
    std::vector<std::string> overrides;
    try {
        const py::object d = py::module_::import("json").attr("loads")(
            py::module_::import("pathlib").attr("Path")(side).attr("read_text")());
        toml = d["toml"].cast<std::string>(), file = d["file"].cast<std::string>();
        overrides = d["overrides"].cast<std::vector<std::string>>();
    } catch (const std::exception& e) {  // (not JSON, or not the keys Simulation.save writes)
        throw rodem::SceneError(side + ": not a scene as Simulation.save writes it (" + e.what() + ")");
    }
    return PyScene::load(toml, file, overrides);
}

/// tables as a dict for Scene(...) and to_toml(...): SceneError for anything else.
py::dict tables_of(const py::object& tables) {
    if (tables.is_none()) return {};
    if (!py::isinstance<py::dict>(tables))
        throw rodem::SceneError("<python>: the tables must be a dict of tables ({'simulation': {...}, ...}), not " +
                                py::str(py::type::handle_of(tables).attr("__name__")).cast<std::string>());
    return tables.cast<py::dict>();
}

void bind_scene(py::module_& m) {
    py::class_<PyScene>(m, "Scene",
                        "A validated scene: rodem.load_scene(path), or Scene(tables) from the TOML tables as dicts.")
        .def(py::init([](const py::object& tables, const py::object& overrides, const py::kwargs& kw) {
                 py::dict d = tables_of(tables);
                 for (const auto& [k, v] : kw) d[k] = v;
                 return rodem::python::to_scene(d, overrides);
             }),
             py::arg("tables") = py::none(), py::kw_only(), py::arg("overrides") = py::none(),
             "Scene({'simulation': {...}, 'material': [...], 'rod': [...]}) or Scene(simulation={...}, ...): "
             "the TOML tables as dicts (keys as in docs/scenes.md), loaded as a file is. SceneError for a bad value.")
        .def_property_readonly("dimension", [](const PyScene& s) { return s.scene.simulation.dimension; },
                               "2 or 3 (simulation.dimension)")
        .def_property_readonly("duration", [](const PyScene& s) { return s.scene.simulation.duration; },
                               "simulation.duration [s]: the time run() steps to by default")
        .def_property_readonly("toml", [](const PyScene& s) { return s.text; },
                               "the TOML text it was loaded from (the lines its messages refer to)")
        .def_property_readonly("file", [](const PyScene& s) { return s.file; },
                               "its file name in messages (<python> for a dict scene)")
        .def_property_readonly("overrides", [](const PyScene& s) { return s.overrides; },
                               "its overrides as `key=value` strings, as `rodem run --set` takes them")
        .def("with_overrides", [](const PyScene& s, const py::object& ov) { return rodem::python::to_scene(py::cast(s), ov); },
             py::arg("overrides"), "the same scene with more overrides ({'material.0.friction': 0.3})")
        .def("__repr__", [](const PyScene& s) {
            return "<rodem.Scene " + s.file + ", " + std::to_string(s.scene.simulation.dimension) + "D, " +
                   std::to_string(s.scene.rods.size()) + " rods>";
        });
    m.def("to_toml", [](const py::object& tables) { return rodem::python::toml_text(tables_of(tables)); },
          py::arg("tables"), "the TOML text that Scene(tables) loads (the lines its messages refer to)");
    m.def("load_scene", [](const py::object& path, const py::object& overrides) { return rodem::python::to_scene(path, overrides); },
          py::arg("path"), py::arg("overrides") = py::none(),
          "reads a TOML scene as `rodem run` does; overrides {'simulation.duration': 0.1} as `rodem run --set`");
}

void bind_views(py::class_<SimBase>& c) {
    struct Field {
        const char* name;
        const char* doc;
    };
    static const Field fields[] = {
        {"positions", "centres [m], (n, dim): a read-only view in storage order (docs/python.md, Arrays)"},
        {"velocities", "centre velocities [m/s], (n, dim): a read-only view in storage order"},
        {"axes", "unit axes, (n, dim): a read-only view in storage order"},
        {"angular_velocities", "angular velocities [rad/s], (n,) in 2D, (n, 3) in 3D: a read-only view"},
        {"angular_momenta", "angular momenta [kg m^2/s] (world frame), (n,) in 2D, (n, 3) in 3D: a read-only view"},
        {"forces", "total forces [N] of the last force pass, (n, dim): a read-only view"},
        {"torques", "total torques [N m] of the last force pass, (n,) in 2D, (n, 3) in 3D: a read-only view"},
        {"masses", "masses [kg], (n,): a read-only view"},
        {"inertias", "principal moments of inertia [kg m^2], (n,) in 2D, (n, 3) in 3D: a read-only view"},
        {"ids", "body ids, (n,) int32: row k of every view is body ids[k]"},
        {"sphere_positions", "sphere centres [m], (m, dim), per sphere: a read-only view"},
        {"sphere_radii", "sphere radii [m], (m,): a read-only view"},
        {"sphere_bodies", "each sphere's body (storage index), (m,) int32: a read-only view"},
    };
    for (const auto& f : fields) {
        const std::string name = f.name;
        c.def_property_readonly(
            f.name, [name](const py::object& self) { return self.cast<SimBase&>().view(name, self); }, f.doc);
    }
    c.def("set_positions", [](SimBase& s, const py::array_t<double>& v) { s.set_field("positions", v); }, py::arg("x"),
          "sets every centre [m] from an array shaped as positions (storage order); the spheres move along");
    c.def("set_velocities", [](SimBase& s, const py::array_t<double>& v) { s.set_field("velocities", v); }, py::arg("v"),
          "sets every centre velocity [m/s] from an array shaped as velocities (storage order)");
}

void bind_simulation(py::module_& m) {
    py::class_<SimBase> c(m, "Simulation",
                          "A scene's solver and run loop, 2D or 3D by the scene: the run of `rodem run`, stepped from "
                          "Python, with the state as NumPy arrays.");
    c.def(py::init([](const py::object& scene, bool force, const py::object& out_dir, bool overwrite,
                      bool allow_unstable) {
              PyScene s = rodem::python::to_scene(scene, py::none());
              s.scene.allow_unstable = allow_unstable;
              return rodem::python::make_simulation(std::move(s), force, "", out_dir.is_none() ? "" : path_of(out_dir),
                                                overwrite);
          }),
          py::arg("scene"), py::kw_only(), py::arg("force") = false, py::arg("out_dir") = py::none(),
          py::arg("overwrite") = false, py::arg("allow_unstable") = false,
          "builds the solver of a Scene (or a path, or a dict of tables) and makes rodem run's checks (SceneError); "
          "out_dir: write rodem run's outputs there as it steps")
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
        .def_property_readonly("dimension", &SimBase::dimension, "2 or 3")
        .def_property_readonly("time", &SimBase::time, "the simulated time [s]")
        .def_property_readonly("dt", &SimBase::dt, "the time step [s]")
        .def_property_readonly("steps", &SimBase::steps, "steps done since t = 0")
        .def_property_readonly("n_bodies", &SimBase::n_bodies, "bodies now (mobile and fixed)")
        .def(
            "steps_at",
            [](const SimBase& s, double t) {
                if (std::isnan(t)) throw py::value_error("steps_at(): t is NaN");
                return s.steps_at(t);
            },
            py::arg("t"), "the step of time t [s], as rodem run counts them")
        .def_property_readonly("scene", &SimBase::scene, "the Scene it runs")
        .def(
            "step",
            [](SimBase& s, long n) {
                s.advance(n <= 0 ? s.steps() : s.steps() + std::min(n, std::numeric_limits<long>::max() - s.steps()));
            },
            py::arg("n") = 1,
            "n steps, each followed by the run's phases (sink, sources, statistics, outputs); Ctrl-C raises "
            "KeyboardInterrupt between steps, and stepping may go on")
        .def("run", &run, py::arg("until") = py::none(), py::arg("every") = py::none(), py::arg("callback") = py::none(),
             "steps to time until [s] (default: the scene's duration), calling callback(sim) every `every` [s] and at "
             "the end (False stops); ValueError for a time that is not finite or is before now")
        .def("save", &save, py::arg("path"), "the checkpoint, and its scene in PATH.scene.json (OSError if unwritable)")
        .def("add_rod", [](SimBase& s, const py::kwargs& kw) { return s.add_rod(kw); },
             "adds a rod (keys of a [[rod]] table); returns its id")
        .def("remove_bodies", &SimBase::remove_bodies, py::arg("ids"),
             "removes the bodies with these ids (ValueError for an id not present)")
        .def_property("record_contacts", &SimBase::record_contacts, &SimBase::set_record_contacts,
                      "whether the force passes list their contacts for contacts() (off by default: a cost)")
        .def("contacts", &SimBase::contacts,
             "the contacts that pushed in the last force pass (record_contacts on), as a dict of arrays")
        .def("kinetic_energy", &SimBase::kinetic_energy, "the kinetic energy [J], translation and rotation")
        .def("linear_momentum", &SimBase::linear_momentum, "the total linear momentum [kg m/s], an array of dim")
        .def("angular_momentum", &SimBase::angular_momentum,
             "the total angular momentum [kg m^2/s] about the origin: a float in 2D, an array of 3 in 3D")
        .def("write_vtk", [](SimBase& s, const py::object& d) { const auto p = path_of(d);
                 write_or_raise("", [&] { s.write_vtk(p); }); }, py::arg("dir"),
             "one ParaView frame DIR/frame_NNNNNN.vtp, and DIR/rods.pvd listing this simulation's frames there")
        .def("write_state", [](const SimBase& s, const py::object& p) { const auto f = path_of(p);
                 write_or_raise(f, [&] { s.write_state(f); }); }, py::arg("path"),
             "final_state.csv of rodem run (bodies by id, 17 significant digits); OSError if unwritable")
        .def_property_readonly("counters", &SimBase::counters,
                               "dict: inserted, dropped (sources), discharged_count, discharged_mass [kg], in_hopper")
        .def_property_readonly("discharge", &SimBase::series,
                               "dict of arrays, the rows of discharge.csv so far: t, discharged_mass, ...")
        .def("finish", [](SimBase& s, double w) { write_or_raise("", [&] { s.finish_outputs(w); }); },
             py::arg("wall_seconds") = 0.0,
             "writes the end-of-run files of rodem run into out_dir; once (again: nothing); then the "
             "simulation is over (step, run and save raise SimulationError)");
    bind_views(c);
}

}  // namespace

PYBIND11_MODULE(_rodem, m) {
    m.doc() = "rodem: DEM of superposed rigid rods (docs/python.md)";
    // Named as users see them (rodem.Simulation, also in signatures), not rodem._rodem.Simulation.
    m.attr("__name__") = "rodem";
    m.attr("__version__") = RODEM_VERSION;
    const auto scene_error = py::register_exception<rodem::SceneError>(m, "SceneError", PyExc_ValueError);
    const auto sim_error = py::register_exception<rodem::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
    py::setattr(scene_error, "__doc__",
                py::str("A bad scene, override, checkpoint or output directory: `file:line: key: problem`."));
    py::setattr(sim_error, "__doc__",
                py::str("A physics guard stopped the run (body, time, step, cause), or a finished simulation was "
                        "asked to go on."));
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
    m.attr("__name__") = "rodem._rodem";
}
