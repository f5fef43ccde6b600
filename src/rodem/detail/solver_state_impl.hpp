// SPDX-License-Identifier: MIT
// Solver<Dim>'s complete dynamic state as bytes (checkpoints): every body, sphere and contact
// history, the box, the time. Included by solver_impl.hpp only.
#pragma once
#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <string_view>

#include "rodem/io/state_bytes.hpp"
#include "rodem/solver.hpp"

namespace rodem {

namespace detail {
// RodShape has padding: its fields go one by one, so that equal states give equal bytes.
inline void put_field(ByteWriter& w, const std::vector<RodShape>& shapes) {
    w.put(static_cast<std::uint64_t>(shapes.size()));
    for (const auto& s : shapes) w.put(s.N), w.put(s.d), w.put(s.s), w.put(s.L_core);
}
template <class T>
void put_field(ByteWriter& w, const std::vector<T>& field) {
    w.put(field);
}
template <class T>
void get_field(ByteReader& r, std::vector<T>& field) {
    r.get(field);
}
inline void get_field(ByteReader& r, std::vector<RodShape>& shapes) {
    constexpr std::size_t bytes = sizeof(int) + 3 * sizeof(double);
    std::uint64_t n = 0;
    r.get(n);
    if (n > (r.bytes.size() - r.pos) / bytes) throw std::runtime_error("checkpoint is truncated or corrupt");
    shapes.resize(n);
    for (auto& s : shapes) r.get(s.N), r.get(s.d), r.get(s.s), r.get(s.L_core);
}
}  // namespace detail

template <int Dim>
std::string Solver<Dim>::save_state(bool with_bodies) const {
    // The layout is read back by load_state and checked field by field by io/checkpoint.cpp.
    ByteWriter w;
    Bodies<Dim> none;
    none.first_sphere.assign(1, 0);
    const auto& B = with_bodies ? bodies_ : none;
    // (Without bodies, each per-body field of the solver goes as an empty one of its type.)
    auto per_body = [&](const auto& field) {
        if (with_bodies)
            w.put(field);
        else
            w.put(std::decay_t<decltype(field)>{});
    };
    w.bytes = "RODEMST7";
    w.put(Dim);
    w.put(t_), w.put(dt_), w.put(steps_), w.put(next_id_), w.put(gravity_);
    Bodies<Dim>::each_body_field(B, [&](const auto& field) { detail::put_field(w, field); });
    w.put(B.first_sphere), w.put(B.mobile);
    Bodies<Dim>::each_sphere_field(B, [&](const auto& field) { w.put(field); });
    w.put(has_capsules_);
    per_body(v_pred_), per_body(w_pred_), per_body(ext_force_), per_body(ext_torque_);
    // The box: its bounds (a pressure control moves them), the Lees-Edwards offset now and at
    // the last build, and the bodies' unwrap shifts.
    w.put(periodic_.lo), w.put(periodic_.hi), w.put(periodic_.offset), w.put(periodic_.turns), w.put(neighbors_.built_offset);
    w.put(neighbors_.built_height), per_body(unwrap_);
    neighbors_.save(w, with_bodies);
    return w.bytes;
}

template <int Dim>
void Solver<Dim>::load_state(std::string_view bytes) {
    pass_.forget_lists();  // (the slots belong to the lists being replaced)
    const std::string_view magic = bytes.substr(0, 8);
    if (magic.substr(0, 7) == "RODEMST" && magic != "RODEMST7")
        throw std::runtime_error("a rodem state of an older format: rerun from the start");
    if (magic != "RODEMST7") throw std::runtime_error("not a rodem state (bad magic)");
    ByteReader r{bytes, 8};
    int dim = 0;
    r.get(dim);
    if (dim != Dim) throw std::runtime_error(fmt::format("state is {}D, scene is {}D", dim, Dim));
    auto& B = bodies_;
    r.get(t_), r.get(dt_), r.get(steps_), r.get(next_id_), r.get(gravity_);
    Bodies<Dim>::each_body_field(B, [&](auto& field) { detail::get_field(r, field); });
    r.get(B.first_sphere), r.get(B.mobile);
    Bodies<Dim>::each_sphere_field(B, [&](auto& field) { r.get(field); });
    r.get(has_capsules_);
    r.get(v_pred_), r.get(w_pred_), r.get(ext_force_), r.get(ext_torque_);
    Vec lo = Vec::Zero(), hi = Vec::Zero();
    double offset = 0.0, turns = 0.0;
    r.get(lo), r.get(hi), r.get(offset), r.get(turns), r.get(neighbors_.built_offset), r.get(neighbors_.built_height), r.get(unwrap_);
    if (periodic_.any) {
        // The axes and the fixed bounds are the scene's; a pressure control moves the top (every
        // upper bound without shear).
        constexpr int g = Periodic<Dim>::gradient;
        for (int a = 0; a < Dim; ++a)
            if (lo[a] != periodic_.lo[a] ||
                (hi[a] != periodic_.hi[a] && !(target_pressure_ > 0.0 && (a == g || !periodic_.shear))) ||
                !(hi[a] > lo[a]))
                throw std::runtime_error("state has another periodic box than the scene");
        if (!std::isfinite(offset) || !std::isfinite(turns)) throw std::runtime_error("state has a bad shear offset");
        periodic_.hi = hi, periodic_.offset = offset, periodic_.turns = turns;
        neighbors_.set_box(periodic_);
    }
    speed_bound_.assign(B.x.size(), 0.0);  // (set by every force pass for a mobile body)
    v_step_ = B.v, w_step_ = B.w;          // (likewise)
    spin_bound_.assign(B.x.size(), 0.0);
    bool sizes = B.consistent();
    each_solver_body_field([&](const auto& field) { sizes = sizes && field.size() == B.x.size(); });
    if (!sizes) throw std::runtime_error("state has inconsistent bodies");
    for (int m : B.material)
        if (m < 0 || m >= n_materials_) throw std::runtime_error("state refers to a material the scene lacks");
    neighbors_.load(r);
    if (r.pos != bytes.size()) throw std::runtime_error("state has trailing bytes");
    neighbors_.mark_sphere_blocks(B);  // (not saved: it follows from the blocks and the shapes)
    place_walls(t_);
    if (neighbors_.springs_only) {
        // A gathered state: its lists as they were built, from the reference of that build.
        neighbors_.give_half_skins(neighbors_.half_skins());
        const std::vector<Vec> ref_x = neighbors_.built_positions(), ref_a = neighbors_.built_axes();
        build_at_reference(ref_x, ref_a);
    }
}

// What a solver derives from the scene's bodies when it is built (Solver(scene, constants)).
template <int Dim>
std::string Solver<Dim>::built_constants() const {
    ByteWriter w;
    w.put(neighbors_.skin), w.put(dt_), w.put(t_c_min_), w.put(t_c_single_), w.put(t_c_compound_), w.put(dt_limit_);
    w.put(force_grid_.round_hi), w.put(force_grid_.round_lo), w.put(torque_grid_.round_hi), w.put(torque_grid_.round_lo);
    w.put(next_id_), w.put(has_capsules_), w.put(pressure_time_), w.put(min_height_);
    return w.bytes;
}

template <int Dim>
void Solver<Dim>::adopt_constants(std::string_view bytes) {
    ByteReader r{bytes, 0};
    r.get(neighbors_.skin), r.get(dt_), r.get(t_c_min_), r.get(t_c_single_), r.get(t_c_compound_), r.get(dt_limit_);
    r.get(force_grid_.round_hi), r.get(force_grid_.round_lo), r.get(torque_grid_.round_hi), r.get(torque_grid_.round_lo);
    r.get(next_id_), r.get(has_capsules_), r.get(pressure_time_), r.get(min_height_);
    if (r.pos != bytes.size()) throw std::logic_error("Solver: constants of another layout");
}

}  // namespace rodem
