// SPDX-License-Identifier: MIT
#include "py_sim.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <unordered_map>

#include "rodem/io/output.hpp"
#include "rodem/io/vtk.hpp"
#include "rodem/run/run_outputs.hpp"
#include "rodem/run/simulation.hpp"

namespace py = pybind11;

namespace rodem::python {
namespace {

template <class T>
struct PinOf : Pin {
    std::vector<T>* field;
    std::vector<T> held;  ///< the views' memory while the solver works on a copy, or once detached
    bool detached = false;
    explicit PinOf(std::vector<T>* f) : field(f) {}
    void before() override {
        if (detached) return;
        held = std::move(*field);
        *field = held;
    }
    void after() override {
        if (detached) return;
        if (field->size() != held.size()) {
            detached = true;  // the views keep the values of before the change
            return;
        }
        std::copy(field->begin(), field->end(), held.begin());
        field->swap(held);
        std::vector<T>().swap(held);
    }
};

/// What a view's base holds: its pin and the Python Simulation.
struct Keeper {
    std::shared_ptr<Pin> pin;
    py::object owner;
};

py::array vec_array(const double* p, int n) { return py::array_t<double>(n, p); }
py::object to_py(double v) { return py::float_(v); }
template <class M>
py::object to_py(const M& m) {
    return vec_array(m.data(), static_cast<int>(m.size()));
}

template <int Dim>
class SimImpl final : public SimBase {
  public:
    SimImpl(PyScene scene, bool force, const std::string& checkpoint, const std::string& out_dir, bool overwrite)
        : sim_(scene.scene, force) {
        scene_ = std::move(scene);
        if (!checkpoint.empty()) sim_.restore(checkpoint, std::numeric_limits<long>::max());
        if (!out_dir.empty()) {
            outputs_ = std::make_unique<RunOutputs<Dim>>(sim_, out_dir, checkpoint, overwrite);
            sim_.observe(*outputs_);
        }
        sim_.start();
    }
    int dimension() const override { return Dim; }
    double time() const override { return solver().time(); }
    double dt() const override { return solver().dt(); }
    long steps() const override { return solver().steps(); }
    long steps_at(double t) const override {
        const double s = std::ceil(t / solver().dt() - 1e-9);
        return s < 9e18 ? static_cast<long>(s) : std::numeric_limits<long>::max();
    }
    void advance(long target) override;
    void save(const std::string& path) const override {
        check_not_finished("save()");
        write_file_atomic(path, sim_.checkpoint());
    }
    int add_rod(const py::dict& keys) override;
    void remove_bodies(const std::vector<int>& ids) override;
    int n_bodies() const override { return solver().bodies().n_bodies(); }
    py::array view(const std::string& field, const py::object& owner) override;
    void set_field(const std::string& field, const py::array_t<double>& values) override;
    py::dict contacts() const override;
    bool record_contacts() const override { return solver().record_contacts; }
    void set_record_contacts(bool on) override {
        if (on && !solver().record_contacts) recorded_from_ = solver().steps();
        solver().record_contacts = on;
    }
    double kinetic_energy() const override { return solver().kinetic_energy(); }
    py::array linear_momentum() const override { return to_py(solver().linear_momentum()); }
    py::object angular_momentum() const override { return to_py(solver().angular_momentum()); }
    void write_vtk(const std::string& dir) override;
    void write_state(const std::string& path) const override {
        write_file_atomic(path, std::string(body_columns) + "\n" + body_rows(solver().bodies(), ""));
    }
    py::dict counters() const override;
    py::dict series() const override;
    void finish_outputs(double wall_seconds) override {
        if (!outputs_) throw SimulationError("finish(): this simulation writes no outputs (no out_dir)");
        if (finished_ == Finish::done) return;
        if (finished_ == Finish::failed)
            throw SimulationError("finish(): an earlier finish() failed (its error said why): the outputs are closed");
        // (bodies.csv is closed on the way: whatever happens, the outputs cannot take another step)
        finished_ = Finish::failed;
        outputs_->finish(sim_, wall_seconds);
        finished_ = Finish::done;
    }

  private:
    Solver<Dim>& solver() { return sim_.solver(); }
    const Solver<Dim>& solver() const { return sim_.solver(); }
    template <class E, class T>
    py::array make_view(std::vector<T>& field, const py::object& owner);
    /// Index of each id listed (ValueError for one not in the system).
    std::vector<int> indices_of(const std::vector<int>& ids) const;

    Simulation<Dim> sim_;
    std::unique_ptr<RunOutputs<Dim>> outputs_;
    std::map<const void*, std::weak_ptr<Pin>> field_pins_;
    std::map<std::string, std::vector<std::pair<double, std::string>>> vtk_frames_;
    long recorded_from_ = 0;  ///< contacts() lists the passes of the steps after this one
};

template <int Dim>
void SimImpl<Dim>::advance(long target) {
    check_not_finished("step()");
    Changing c(*this);
    // Chunks of whole steps of about 0.1 s of wall time, the GIL released during each, signals
    // taken between them. Chunks of 16 steps or more end on a multiple of 16, the steps the energy
    // guard checks anyway (Simulation::advance also checks at its target).
    constexpr long every = Simulation<Dim>::energy_every;
    long chunk = every;
    while (steps() < target) {
        long next = steps() + chunk;
        if (chunk >= every) next -= next % every;
        next = std::min(next, target);
        const auto t0 = std::chrono::steady_clock::now();
        {
            py::gil_scoped_release free;
            sim_.advance(next);
        }
        const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (took < 0.05 && chunk < (1L << 40)) chunk *= 2;
        else if (took > 0.2 && chunk > 1) chunk /= 2;
    }
}

template <int Dim>
template <class E, class T>
py::array SimImpl<Dim>::make_view(std::vector<T>& field, const py::object& owner) {
    static_assert(sizeof(T) % sizeof(E) == 0);
    constexpr py::ssize_t comps = sizeof(T) / sizeof(E);
    std::shared_ptr<Pin> pin = field_pins_[&field].lock();
    if (!pin || static_cast<PinOf<T>*>(pin.get())->detached) {
        pin = std::make_shared<PinOf<T>>(&field);
        field_pins_[&field] = pin;
        pins_.push_back(pin);
    }
    py::capsule base(new Keeper{pin, owner}, [](void* p) { delete static_cast<Keeper*>(p); });
    const auto n = static_cast<py::ssize_t>(field.size());
    std::vector<py::ssize_t> shape{n}, strides{static_cast<py::ssize_t>(sizeof(T))};
    if (comps > 1) shape.push_back(comps), strides.push_back(sizeof(E));
    static const E none{};  // (an empty field may have no storage)
    py::array a(py::dtype::of<E>(), shape, strides, n > 0 ? reinterpret_cast<const E*>(field.data()) : &none, base);
    a.attr("setflags")(py::arg("write") = false);
    return a;
}

template <int Dim>
py::array SimImpl<Dim>::view(const std::string& f, const py::object& owner) {
    auto& b = solver().bodies();
    if (f == "positions") return make_view<double>(b.x, owner);
    if (f == "velocities") return make_view<double>(b.v, owner);
    if (f == "axes") return make_view<double>(b.a, owner);
    if (f == "angular_velocities") return make_view<double>(b.w, owner);
    if (f == "angular_momenta") return make_view<double>(b.l, owner);
    if (f == "forces") return make_view<double>(b.force, owner);
    if (f == "torques") return make_view<double>(b.torque, owner);
    if (f == "masses") return make_view<double>(b.mass, owner);
    if (f == "inertias") return make_view<double>(b.inertia, owner);
    if (f == "ids") return make_view<int>(b.id, owner);
    if (f == "sphere_positions") return make_view<double>(b.sphere_x, owner);
    if (f == "sphere_radii") return make_view<double>(b.sphere_r, owner);
    if (f == "sphere_bodies") return make_view<int>(b.sphere_body, owner);
    throw std::invalid_argument("no field " + f);
}

template <int Dim>
void SimImpl<Dim>::set_field(const std::string& f, const py::array_t<double>& values) {
    auto& b = solver().bodies();
    const auto in = values.template unchecked<2>();
    if (in.shape(0) != b.n_bodies() || in.shape(1) != Dim)
        throw py::value_error(fmt::format("{}: expected an array of shape ({}, {}), in storage order (ids)", f,
                                          b.n_bodies(), Dim));
    auto& field = f == "positions" ? b.x : b.v;
    auto& ref = sim_.state().energy.ref;
    for (int i = 0; i < b.n_bodies(); ++i) {
        for (int a = 0; a < Dim; ++a) field[i][a] = in(i, a);
        if (f == "positions") {
            if (b.shape[i].is_sphere())
                b.sphere_x[b.first_sphere[i]] = b.x[i];
            else
                b.update_spheres(i);
        }
        // The energy guard takes this body's energy as new: it changed from outside the physics.
        const auto id = static_cast<std::size_t>(b.id[i]);
        if (2 * id + 1 < ref.size()) ref[2 * id] = ref[2 * id + 1] = std::numeric_limits<double>::quiet_NaN();
    }
    check_energy(solver(), sim_.state().energy);
}

template <int Dim>
std::vector<int> SimImpl<Dim>::indices_of(const std::vector<int>& ids) const {
    const auto& b = solver().bodies();
    std::unordered_map<int, int> index;
    for (int i = 0; i < b.n_bodies(); ++i) index[b.id[i]] = i;
    std::vector<int> o;
    for (int id : ids) {
        const auto it = index.find(id);
        if (it == index.end()) throw py::value_error(fmt::format("no body with id {}", id));
        o.push_back(it->second);
    }
    std::sort(o.begin(), o.end());
    o.erase(std::unique(o.begin(), o.end()), o.end());
    return o;
}

template <int Dim>
int SimImpl<Dim>::add_rod(const py::dict& keys) {
    py::dict tables;
    py::list rods;
    rods.append(keys);
    tables["rod"] = rods;
    // The scene with one more [[rod]]: the loader checks the rod as it checks a scene's.
    const PyScene with = scene_.with_text("\n" + toml_text(tables));
    Changing c(*this);
    const int i = solver().add_body(with.scene.rods.back());
    return solver().bodies().id[i];
}

template <int Dim>
void SimImpl<Dim>::remove_bodies(const std::vector<int>& ids) {
    const std::vector<int> idx = indices_of(ids);
    Changing c(*this);
    solver().remove_bodies(idx);
}

template <int Dim>
py::dict SimImpl<Dim>::contacts() const {
    if (!solver().record_contacts)
        throw std::runtime_error(
            "contacts(): the force passes list no contacts: set record_contacts = True, then step");
    if (solver().steps() <= recorded_from_)
        throw std::runtime_error(
            "contacts(): no force pass has been recorded yet: step first");
    const auto& rec = solver().recorded_contacts();
    const auto n = static_cast<py::ssize_t>(rec.size());
    auto ints = [&] { return py::array_t<int>(n); };
    auto vecs = [&] { return py::array_t<double>({n, py::ssize_t{Dim}}); };
    py::array_t<int> bi = ints(), bj = ints(), si = ints(), sj = ints(), wall = ints();
    py::array_t<double> overlap(n), point = vecs(), normal = vecs(), fn = vecs(), ft = vecs();
    auto ubi = bi.mutable_unchecked<1>(), ubj = bj.mutable_unchecked<1>(), usi = si.mutable_unchecked<1>(),
         usj = sj.mutable_unchecked<1>(), uw = wall.mutable_unchecked<1>();
    auto uo = overlap.mutable_unchecked<1>();
    auto up = point.mutable_unchecked<2>(), un = normal.mutable_unchecked<2>(), ufn = fn.mutable_unchecked<2>(),
         uft = ft.mutable_unchecked<2>();
    for (py::ssize_t k = 0; k < n; ++k) {
        const auto& c = rec[k];
        const bool to_wall = c.body_j < 0;
        ubi(k) = c.body_i, ubj(k) = to_wall ? -1 : c.body_j;
        usi(k) = c.sphere_i, usj(k) = to_wall ? -1 : c.sphere_j, uw(k) = to_wall ? c.sphere_j : -1;
        uo(k) = c.overlap;
        for (int a = 0; a < Dim; ++a) {
            up(k, a) = c.point[a], un(k, a) = c.normal[a];
            ufn(k, a) = c.normal_force[a], uft(k, a) = c.tangential_force[a];
        }
    }
    py::dict o;
    o["body_i"] = bi, o["body_j"] = bj, o["sphere_i"] = si, o["sphere_j"] = sj, o["wall"] = wall;
    o["overlap"] = overlap, o["point"] = point, o["normal"] = normal;
    o["normal_force"] = fn, o["tangential_force"] = ft;
    return o;
}

template <int Dim>
void SimImpl<Dim>::write_vtk(const std::string& dir) {
    std::filesystem::create_directories(dir);
    auto& frames = vtk_frames_[std::filesystem::absolute(dir).lexically_normal().string()];
    const std::string name = fmt::format("frame_{:06d}.vtp", frames.size());
    write_file_atomic(std::filesystem::path(dir) / name, vtp_text(solver().bodies()));
    frames.emplace_back(solver().time(), name);
    write_file_atomic(std::filesystem::path(dir) / "rods.pvd", pvd_text(frames));
}

template <int Dim>
py::dict SimImpl<Dim>::counters() const {
    const auto& st = sim_.state();
    long inserted = 0, dropped = 0;
    for (const auto& s : st.sources) inserted += s.inserted, dropped += s.dropped;
    py::dict o;
    o["inserted"] = inserted, o["dropped"] = dropped, o["discharged_count"] = st.discharged_count;
    o["discharged_mass"] = st.discharged_mass, o["in_hopper"] = sim_.in_hopper();
    return o;
}

template <int Dim>
py::dict SimImpl<Dim>::series() const {
    // discharge.csv's rows so far: t, discharged_mass, discharged_count, in_hopper_count, flow_rate
    const std::string& rows = sim_.state().discharge_rows;
    std::vector<double> v;
    for (const char* p = rows.c_str(); *p;) {
        char* end = nullptr;
        v.push_back(std::strtod(p, &end));
        p = *end ? end + 1 : end;
    }
    const auto n = static_cast<py::ssize_t>(v.size() / 5);
    py::array_t<double> a({n, py::ssize_t{5}}, v.data());
    py::dict o;
    const char* names[] = {"t", "discharged_mass", "discharged_count", "in_hopper_count", "flow_rate"};
    for (int k = 0; k < 5; ++k) o[names[k]] = a[py::make_tuple(py::slice(0, n, 1), k)].attr("copy")();
    return o;
}

}  // namespace

void SimBase::check_not_finished(const char* what) const {
    if (finished_ != Finish::no)
        throw SimulationError(fmt::format("{}: finish() has written the end-of-run files: this simulation is over "
                                          "(save() before finish() to continue it later)", what));
}

SimBase::Changing::Changing(SimBase& s) {
    auto& w = s.pins_;
    w.erase(std::remove_if(w.begin(), w.end(), [](const auto& p) { return p.expired(); }), w.end());
    for (const auto& p : w)
        if (auto l = p.lock()) pins.push_back(std::move(l));
    for (auto& p : pins) p->before();
}

SimBase::Changing::~Changing() {
    for (auto& p : pins) p->after();
}

std::unique_ptr<SimBase> make_simulation(PyScene scene, bool force, const std::string& checkpoint,
                                         const std::string& out_dir, bool overwrite) {
    if (scene.scene.simulation.dimension == 2)
        return std::make_unique<SimImpl<2>>(std::move(scene), force, checkpoint, out_dir, overwrite);
    return std::make_unique<SimImpl<3>>(std::move(scene), force, checkpoint, out_dir, overwrite);
}

}  // namespace rodem::python
