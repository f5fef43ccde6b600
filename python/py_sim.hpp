// SPDX-License-Identifier: MIT
// The Python module's Simulation: a Simulation<2> or Simulation<3> behind one interface
// (SimBase), chosen by the scene's dimension, with the state as NumPy arrays.
//
// Views. An array of a per-body field is a read-only view of the solver's own storage (no
// copy), whose base keeps the Python Simulation alive. A step may reallocate that storage (bodies
// poured, discharged, added or removed, or renumbered in cell order at a neighbour rebuild), so
// each live view is pinned: during every call that changes the system, the view's memory is set
// aside and the solver works on a copy of the field; afterwards the field's values are copied
// back into the view's memory, which the solver then uses again. A view thus keeps tracking the
// solver, in storage order, for as long as the number of bodies stays the same; when it changes,
// the view keeps the values of before the change (detached) and a new view must be taken. Costs:
// nothing while no view is alive; two copies of each viewed field per changing call otherwise.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "py_scene.hpp"

namespace rodem::python {

/// A field behind live views (see above).
struct Pin {
    virtual ~Pin() = default;
    virtual void before() = 0;
    virtual void after() = 0;
};

class SimBase {
  public:
    virtual ~SimBase() = default;
    virtual int dimension() const = 0;
    virtual double time() const = 0;
    virtual double dt() const = 0;
    virtual long steps() const = 0;
    virtual long steps_at(double t) const = 0;  ///< the step of time t [s]
    /// Steps to `target`, in whole steps, taking signals about every 0.1 s of wall time (Ctrl-C:
    /// KeyboardInterrupt, raised between steps with the state whole: stepping may continue).
    virtual void advance(long target) = 0;
    virtual void save(const std::string& path) const = 0;
    virtual int add_rod(const pybind11::dict& keys) = 0;
    virtual void remove_bodies(const std::vector<int>& ids) = 0;
    virtual int n_bodies() const = 0;
    /// A view of a per-body field by name ("positions", ...), base `owner`.
    virtual pybind11::array view(const std::string& field, const pybind11::object& owner) = 0;
    virtual void set_field(const std::string& field, const pybind11::array_t<double>& values) = 0;
    virtual pybind11::dict contacts() const = 0;
    virtual bool record_contacts() const = 0;
    virtual void set_record_contacts(bool on) = 0;
    virtual double kinetic_energy() const = 0;
    virtual pybind11::array linear_momentum() const = 0;
    virtual pybind11::object angular_momentum() const = 0;
    virtual void write_vtk(const std::string& dir) = 0;
    virtual void write_state(const std::string& path) const = 0;
    virtual pybind11::dict counters() const = 0;
    virtual pybind11::dict series() const = 0;
    /// The end-of-run files; once (a second call does nothing).
    virtual void finish_outputs(double wall_seconds) = 0;
    const PyScene& scene() const { return scene_; }
    /// SimulationError once finish() has run: `what` (step, run, save) would need the outputs open.
    void check_not_finished(const char* what) const;

    /// Pins the live views for the duration of a changing call.
    struct Changing {
        explicit Changing(SimBase& s);
        ~Changing();
        std::vector<std::shared_ptr<Pin>> pins;
    };

  protected:
    PyScene scene_;
    std::vector<std::weak_ptr<Pin>> pins_;
    enum class Finish { no, done, failed } finished_ = Finish::no;
};

/// The simulation of a scene (2D or 3D by its dimension); `checkpoint` (a path, or "") to
/// continue from; `out_dir` (or ""): where to write the outputs of `rodem run`. Raises
/// SceneError as `rodem run` refuses.
std::unique_ptr<SimBase> make_simulation(PyScene scene, bool force, const std::string& checkpoint,
                                         const std::string& out_dir, bool overwrite);

}  // namespace rodem::python
