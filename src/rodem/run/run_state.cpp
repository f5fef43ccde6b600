// SPDX-License-Identifier: MIT
#include "rodem/run/run_state.hpp"

#include <fmt/format.h>

#include <cmath>

#include "rodem/io/checkpoint.hpp"
#include "rodem/io/state_bytes.hpp"
#include "rodem/run/restart.hpp"

namespace rodem {
namespace {

void put_string(ByteWriter& w, std::string_view s) {
    w.put(static_cast<std::uint64_t>(s.size()));
    w.bytes += s;
}
std::string get_string(ByteReader& r) {
    std::uint64_t n = 0;
    r.get(n);
    r.need(n);
    std::string s(r.bytes.substr(r.pos, n));
    r.pos += n;
    return s;
}

}  // namespace

template <int Dim>
std::string checkpoint_file(const Scene& scene, const Solver<Dim>& solver, const LoopState& st, bool with_bodies) {
    ByteWriter w;
    put_string(w, fixed_scene_text(scene, solver.time()));
    w.put(static_cast<std::uint64_t>(st.sources.size()));
    for (const auto& s : st.sources) w.put(s.rng.s), w.put(s.inserted), w.put(s.dropped), w.put(s.retry_step);
    w.put(st.discharged_mass), w.put(st.discharged_count), w.put(st.last_stats_t), w.put(st.last_stats_mass);
    w.put(st.have_stats);
    w.put(static_cast<std::uint64_t>(st.frames.size()));
    for (const auto& [t, f] : st.frames) w.put(t), put_string(w, f);
    put_string(w, st.discharge_rows);
    put_string(w, st.orientation_rows);
    w.put(st.series_every), w.put(st.series_bytes), w.put(st.series_crc);
    w.put(st.energy.ref);
    put_string(w, solver.save_state(with_bodies));
    return seal_checkpoint(Dim, w.bytes);
}

namespace {
template <int Dim>
void restore_payload(const std::string& payload, const std::string& path, const Scene& scene, long n_steps,
                     Solver<Dim>& solver, LoopState& st) {
    auto bad = [&](const std::string& why) { throw SceneError(path + ": " + why); };
    std::string state, fixed;
    LoopState in = st;
    try {
        ByteReader r{payload, 0};
        fixed = get_string(r);
        std::uint64_t n = 0;
        r.get(n);
        if (n != in.sources.size()) bad(fmt::format("the checkpoint has {} sources, the scene {}", n, in.sources.size()));
        for (auto& s : in.sources) r.get(s.rng.s), r.get(s.inserted), r.get(s.dropped), r.get(s.retry_step);
        r.get(in.discharged_mass), r.get(in.discharged_count), r.get(in.last_stats_t), r.get(in.last_stats_mass);
        r.get(in.have_stats);
        r.get(n);
        r.need(n > payload.size() / 16 ? payload.size() + 1 : n * 16);  // (a time and a length each, at least)
        in.frames.resize(n);
        for (auto& [t, f] : in.frames) r.get(t), f = get_string(r);
        in.discharge_rows = get_string(r);
        in.orientation_rows = get_string(r);
        r.get(in.series_every), r.get(in.series_bytes), r.get(in.series_crc);
        r.get(in.energy.ref);
        state = get_string(r);
        if (r.pos != payload.size()) bad("corrupt checkpoint: trailing bytes");
    } catch (const SceneError&) {
        throw;
    } catch (const std::exception& e) {
        bad(std::string("corrupt checkpoint: ") + e.what());
    }
    StateFacts facts;
    if (const std::string why = check_state<Dim>(state, static_cast<int>(scene.materials.size()),
                                                 static_cast<int>(scene.walls.size()), facts);
        !why.empty())
        bad("corrupt checkpoint: " + why);
    if (const std::string diff = fixed_scene_differences(fixed, fixed_scene_text(scene, facts.time)); !diff.empty())
        bad("the scene differs from the checkpoint's in what a restart keeps: " + diff +
            " (a restart may change only simulation.duration, [output] and remove_at of walls not yet removed)");
    // The scene fixes the time step and gravity; a state with others is not this run's.
    bool same_gravity = true;
    for (int a = 0; a < Dim; ++a) same_gravity = same_gravity && facts.gravity[a] == solver.gravity()[a];
    if (facts.dt != solver.dt() || !same_gravity ||
        std::abs(facts.time - static_cast<double>(facts.steps) * facts.dt) > 1e-6 * facts.time + facts.dt)
        bad("corrupt checkpoint: its time step, time or gravity do not match the scene's");
    if (facts.steps >= n_steps)
        bad(fmt::format("the checkpoint is at t = {:.9g} s (step {}), at or past the end of the run (t = {:.9g} s, "
                        "step {}): raise simulation.duration to continue",
                        facts.time, facts.steps, scene.simulation.duration, n_steps));
    for (const auto& s : in.sources)
        if (s.inserted < 0 || s.dropped < 0 || s.retry_step < 0) bad("corrupt checkpoint: bad source counters");
    try {
        solver.load_state(state);
    } catch (const std::exception& e) {
        bad(std::string("corrupt checkpoint: ") + e.what());
    }
    st = std::move(in);
}
}  // namespace

template <int Dim>
void restore_checkpoint(const std::string& path, const Scene& scene, long n_steps, Solver<Dim>& solver, LoopState& st) {
    restore_payload(read_checkpoint(path, Dim), path, scene, n_steps, solver, st);
}

template <int Dim>
void restore_checkpoint_bytes(std::string_view file, const std::string& path, const Scene& scene, long n_steps,
                              Solver<Dim>& solver, LoopState& st) {
    restore_payload(unseal_checkpoint(file, Dim, path), path, scene, n_steps, solver, st);
}

template std::string checkpoint_file<2>(const Scene&, const Solver<2>&, const LoopState&, bool);
template std::string checkpoint_file<3>(const Scene&, const Solver<3>&, const LoopState&, bool);
template void restore_checkpoint_bytes<2>(std::string_view, const std::string&, const Scene&, long, Solver<2>&,
                                          LoopState&);
template void restore_checkpoint_bytes<3>(std::string_view, const std::string&, const Scene&, long, Solver<3>&,
                                          LoopState&);
template void restore_checkpoint<2>(const std::string&, const Scene&, long, Solver<2>&, LoopState&);
template void restore_checkpoint<3>(const std::string&, const Scene&, long, Solver<3>&, LoopState&);

}  // namespace rodem
