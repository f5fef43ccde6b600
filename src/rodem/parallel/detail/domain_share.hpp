// SPDX-License-Identifier: MIT
// Domain<Dim>: sharing the bodies out (distribute, redistribute) and the ghosts' refresh.
// Included by domain_impl.hpp only.
#pragma once

namespace rodem {

template <int Dim>
void Domain<Dim>::distribute(Solver<Dim>& s) {
    // Process 0 holds the scene (built, or restored from a checkpoint): it gives the cut every
    // body, then sends each to its owner and to the processes within reach. The others built the
    // scene without its bodies (Solver(scene, constants)) and restored none.
    const auto& B = s.bodies_;
    if (!comm_.root() && B.n_bodies() > 0)
        throw std::logic_error(fmt::format("process {}: {} bodies before the share-out", comm_.rank(), B.n_bodies()));
    held_max_ = B.n_bodies();
    set_reach(s, 0.5 * s.neighbors_.skin);  // (the thinnest cut allowed: by the ungrown skin)
    std::vector<Point> points;
    std::vector<double> weights;
    std::vector<long> ids;
    for (int b = 0; b < B.n_bodies(); ++b) {
        points.push_back(detail::point_of<Dim>(B.x[b]));
        weights.push_back(1.0 + 2.0 * B.shape[b].N);  // (no lists yet: see rebalance)
        ids.push_back(B.id[b]);
    }
    partition_.balance(comm_, points, weights, ids);
    check_thickness(s);
    // The lists at once, as the whole scene's were built (at the start, or restored), from that
    // build's reference (each body's pose then) with its skins: so the rebuilds come at the
    // steps a single process's would, and a periodic box wraps its bodies at the same steps (a
    // wrap moves a centre's last bits).
    const bool current = comm_.any(comm_.root() && !s.neighbors_.stale(B));
    std::vector<Reference> reference;  // (process 0: by id)
    if (current && comm_.root()) {
        reference.resize(s.next_id_);
        for (int b = 0; b < B.n_bodies(); ++b)
            reference[B.id[b]] = {B.id[b], s.neighbors_.built_positions()[b], s.neighbors_.built_axes()[b], 0.0};
    }
    share(s, true);
    s.domain_ = this;
    if (!current) return;  // (the first step builds them)
    const std::vector<Reference> mine = references_from_root(s, reference);
    std::vector<Vec> ref_x, ref_a;
    for (int b = 0; b < B.n_bodies(); ++b) ref_x.push_back(mine[b].x), ref_a.push_back(mine[b].a);
    s.build_at_reference(ref_x, ref_a);
}

template <int Dim>
std::vector<typename Domain<Dim>::Reference> Domain<Dim>::references_from_root(const Solver<Dim>& s,
                                                                              const std::vector<Reference>& by_id) {
    using detail::get_raw;
    using detail::put_raw;
    const auto& B = s.bodies_;
    // Each process asks for the bodies it holds, by id; process 0 answers each in that order.
    std::string ask;
    for (int b = 0; b < B.n_bodies(); ++b) put_raw(ask, B.id[b]);
    const std::vector<std::string> asked = comm_.gather(ask);
    std::vector<parallel::Comm::Message> out;
    for (std::size_t r = 0; r < asked.size(); ++r) {
        std::string answer;
        for (std::size_t pos = 0; pos < asked[r].size();) {
            const Reference& ref = by_id.at(static_cast<std::size_t>(get_raw<int>(asked[r], pos)));
            put_raw(answer, ref.x), put_raw(answer, ref.a);
        }
        out.push_back({static_cast<int>(r), std::move(answer)});
    }
    const auto in = comm_.exchange(out);
    const std::string none;
    const std::string& bytes = in.empty() ? none : in.front().second;
    if (bytes.size() != static_cast<std::size_t>(B.n_bodies()) * 2 * sizeof(Vec))
        throw std::logic_error(fmt::format("process {}: build references for {} bytes, {} bodies held", comm_.rank(),
                                           bytes.size(), B.n_bodies()));
    std::vector<Reference> mine(B.n_bodies());
    std::size_t pos = 0;
    for (int b = 0; b < B.n_bodies(); ++b) {
        mine[b].id = B.id[b], mine[b].h = 0.0;
        mine[b].x = get_raw<Vec>(bytes, pos), mine[b].a = get_raw<Vec>(bytes, pos);
    }
    return mine;
}

template <int Dim>
void Domain<Dim>::check_thickness(const Solver<Dim>& s) const {
    const auto& B = s.bodies_;
    // The bodies' extent over every process (process 0 alone holds them here), so that every
    // process finds the same and refuses alike.
    std::array<double, 2 * Dim> ext;
    ext.fill(-std::numeric_limits<double>::infinity());
    for (int b = 0; b < B.n_bodies(); ++b)
        for (int a = 0; a < Dim; ++a)
            ext[a] = std::max(ext[a], -B.x[b][a]), ext[Dim + a] = std::max(ext[Dim + a], B.x[b][a]);
    comm_.max(ext.data(), 2 * Dim);
    if (comm_.size() < 2 || !(ext[Dim] >= -ext[0])) return;  // (no bodies)
    Point lo, hi;
    for (int a = 0; a < Dim; ++a) lo[a] = -ext[a] - 0.5 * reach_, hi[a] = ext[Dim + a] + 0.5 * reach_;  // (roughly)
    const double thin = partition_.thinnest(lo, hi);
    if (thin >= reach_) return;
    // Boxes at least a reach wide: about as many as fit along each axis.
    double fit = 1.0;
    for (int a = 0; a < Dim; ++a) fit *= std::max(1.0, std::floor((hi[a] - lo[a]) / reach_));
    throw DomainError(fmt::format("{} processes: the thinnest subdomain would be {:.4g} m across, less than the "
                                  "contact reach {:.4g} m; this scene allows at most {} process{}",
                                  comm_.size(), thin, reach_, static_cast<long>(fit), fit > 1.0 ? "es" : ""));
}

template <int Dim>
void Domain<Dim>::redistribute(Solver<Dim>& s) {
    if (builds_ > 0 && builds_ % rebalance_every == 0) rebalance(s, false);
    share(s, false);
}

template <int Dim>
void Domain<Dim>::share(Solver<Dim>& s, bool first) {
    ++builds_;
    auto& B = s.bodies_;
    const int me = comm_.rank(), n_ranks = comm_.size();
    const BodySprings springs = springs_by_body(s);
    // Each body's half skin for the next lists, set by the process that sends it (its owner),
    // so that every process lists its pairs within the same skins (each grows with the body's
    // speed and its partners, NeighborList::set_half_skins): a single process's, through the
    // census over the processes. At the start every process holds every body: the skins of the
    // whole scene's lists when they are current, else the rule without a census. The ghosts
    // reach as far as the largest.
    Census census(*this);
    std::vector<double> half_skins;
    if (first && !s.neighbors_.stale(B)) {
        for (int b = 0; b < B.n_bodies(); ++b) half_skins.push_back(s.neighbors_.half_skin(b));
    } else {
        half_skins = s.neighbors_.next_half_skins(B, first ? nullptr : &census);
    }
    // This process sends the bodies it owns (at the start process 0 holds and sends them all).
    auto sent = [&](int b) { return B.fixed[b] < 2 && (!first || comm_.root()); };
    double half_skin_max = 0.5 * s.neighbors_.skin;
    for (int b = 0; b < B.n_bodies(); ++b)
        if (sent(b)) half_skin_max = std::max(half_skin_max, half_skins[b]);
    set_reach(s, comm_.max(half_skin_max));
    // (Kept from share to share: the megabytes of packages reuse their pages.)
    auto& to = share_out_;
    to.resize(static_cast<std::size_t>(n_ranks));
    for (auto& bytes : to) bytes.clear();
    std::vector<int> near;
    for (int b = 0; b < B.n_bodies(); ++b) {
        if (!sent(b)) continue;
        const int owner = partition_.owner(detail::point_of<Dim>(B.x[b]));
        ranks_near(s, B.x[b], near);
        if (std::find(near.begin(), near.end(), owner) == near.end()) near.push_back(owner);
        for (int d : near) pack(s, b, d == owner, half_skins[b], springs, to[d]);
    }
    // The others' packages travel; this process's own stay where they were packed.
    std::vector<parallel::Comm::Message> out;
    for (int d = 0; d < n_ranks; ++d)
        if (d != me && !to[d].empty()) out.push_back({d, {}}), out.back().second.swap(to[d]);
    const auto received = comm_.exchange(out);
    for (auto& [d, bytes] : out) to[d].swap(bytes);  // (their capacity back)
    std::vector<std::string_view> in_all;
    for (const auto& m : received) in_all.push_back(m.second);
    in_all.push_back(to[me]);
    // Every package, in id order: [bytes][id][...].
    struct Package {
        int id, message;
        std::size_t pos;
    };
    std::vector<Package> packages;
    for (std::size_t m = 0; m < in_all.size(); ++m) {
        std::string_view in = in_all[m];
        for (std::size_t pos = 0; pos < in.size();) {
            std::size_t at = pos;
            const auto bytes = detail::get_raw<std::uint32_t>(in, at);
            packages.push_back({detail::get_raw<int>(in, at), static_cast<int>(m), pos + sizeof(std::uint32_t)});
            pos += sizeof(std::uint32_t) + bytes;
        }
    }
    std::sort(packages.begin(), packages.end(), [](const Package& a, const Package& c) { return a.id < c.id; });
    clear_bodies(s);
    std::vector<PairSpring> pair_springs;
    std::vector<WallSpring> wall_springs;
    std::vector<double> skins;
    for (const Package& p : packages) {
        std::size_t pos = p.pos;
        unpack(s, in_all[p.message], pos, skins, pair_springs, wall_springs);
    }
    install(s, pair_springs, wall_springs);
    if (B.n_spheres() >= s.sort_threshold) {
        // Neighbours close in memory, as a single process renumbers them: the bodies here in
        // cell order (ids name them between processes; the routes list them in id order).
        const std::vector<int> order = s.cell_order();
        s.reorder_bodies(order);
        std::vector<double> sorted(order.size());
        for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = skins[order[k]];
        skins = std::move(sorted);
    }
    s.neighbors_.give_half_skins(std::move(skins));
    s.pass_.forget_lists();
    list_ghosts(s);
    held_max_ = std::max(held_max_, static_cast<long>(B.n_bodies()));
}

template <int Dim>
void Domain<Dim>::clear_bodies(Solver<Dim>& s) {
    auto& B = s.bodies_;
    Bodies<Dim>::each_body_field(B, [](auto& f) { f.clear(); });
    Bodies<Dim>::each_sphere_field(B, [](auto& f) { f.clear(); });
    B.first_sphere.assign(1, 0);
    B.mobile.clear();
    s.each_solver_body_field([](auto& f) { f.clear(); });
}

template <int Dim>
void Domain<Dim>::list_ghosts(const Solver<Dim>& s) {
    // Who refreshes whom: an owner sends each moving body to every other process within reach
    // (as it sent the body whole); a ghost comes from the owner of its centre's box.
    const auto& B = s.bodies_;
    const int me = comm_.rank();
    ghost_to_.assign(comm_.size(), {});
    ghost_from_.assign(comm_.size(), {});
    n_ghosts_ = n_owned_ = 0;
    std::vector<int> near;
    for (int b = 0; b < B.n_bodies(); ++b) {
        if (B.fixed[b] >= 2) {  // (a fixed ghost never moves: no refresh)
            ++n_ghosts_;
            if (B.fixed[b] == 2) ghost_from_[partition_.owner(detail::point_of<Dim>(B.x[b]))].push_back(b);
            continue;
        }
        ++n_owned_;
        if (B.fixed[b] == 1) continue;
        ranks_near(s, B.x[b], near);
        for (int d : near)
            if (d != me) ghost_to_[d].push_back(b);
    }
    // Both ends of a route in id order, whatever the order of the bodies here.
    auto by_id = [&](int a, int c) { return B.id[a] < B.id[c]; };
    for (auto* routes : {&ghost_to_, &ghost_from_})
        for (auto& route : *routes) std::sort(route.begin(), route.end(), by_id);
    ghost_sources_.clear(), ghost_sinks_.clear();
    for (int r = 0; r < comm_.size(); ++r) {
        if (!ghost_from_[r].empty()) ghost_sources_.push_back(r);
        if (!ghost_to_[r].empty()) ghost_sinks_.push_back(r);
    }
}

template <int Dim>
void Domain<Dim>::prune_ghosts(const Solver<Dim>& s) {
    const auto& B = s.bodies_;
    std::vector<char> paired(B.n_bodies(), 0);
    for (const auto* list : {&s.neighbors_.pairs, &s.neighbors_.extra_pairs})
        for (const auto& p : *list) paired[p.bi] = paired[p.bj] = 1;
    // To each source, a flag per ghost of its route, in its order: whether it is still wanted.
    auto& out = routes_to(ghost_sources_);
    for (int r : ghost_sources_) {
        auto& from = ghost_from_[r];
        std::string& wanted = out[r];
        wanted.assign(from.size(), '\0');
        std::size_t kept = 0;
        for (std::size_t m = 0; m < from.size(); ++m)
            if ((wanted[m] = paired[from[m]])) from[kept++] = from[m];
        from.resize(kept);
    }
    comm_.exchange_with(ghost_sources_, out, ghost_sinks_, route_in_);
    for (int sink : ghost_sinks_) {
        const std::string& wanted = route_in_[sink];
        auto& to = ghost_to_[sink];
        if (wanted.size() != to.size())
            throw std::logic_error(fmt::format("process {}: {} ghost flags from process {}, expected {}", comm_.rank(),
                                               wanted.size(), sink, to.size()));
        std::size_t kept = 0;
        for (std::size_t m = 0; m < to.size(); ++m)
            if (wanted[m]) to[kept++] = to[m];
        to.resize(kept);
    }
    ghost_sources_.clear(), ghost_sinks_.clear();
    for (int r = 0; r < comm_.size(); ++r) {
        if (!ghost_from_[r].empty()) ghost_sources_.push_back(r);
        if (!ghost_to_[r].empty()) ghost_sinks_.push_back(r);
    }
    kick_later_.assign(B.n_bodies(), 0);
    for (int r : ghost_sinks_)
        for (int b : ghost_to_[r]) kick_later_[b] = B.fixed[b] == 0;
    kicked_later_.clear();
    for (int b = 0; b < B.n_bodies(); ++b)
        if (kick_later_[b]) kicked_later_.push_back(b);
}

template <int Dim>
void Domain<Dim>::ranks_near(const Solver<Dim>& s, const Vec& x, std::vector<int>& out) const {
    // In a periodic box also the processes near each image (the lists find ghosts across the
    // faces as images of where they are).
    if (!s.periodic_.any) {
        partition_.ranks_within(detail::point_of<Dim>(x), reach_, out);
        return;
    }
    out.clear();
    std::vector<int> near;
    for (const Vec& shift : s.neighbors_.shift) {
        partition_.ranks_within(detail::point_of<Dim>(Vec(x + shift)), reach_, near);
        out.insert(out.end(), near.begin(), near.end());
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
}

template <int Dim>
void Domain<Dim>::gather(const Solver<Dim>& s, Solver<Dim>& whole) const {
    const auto refs = gather_reference(s);
    const auto all = comm_.gather(own_packages(s));
    long blocks[2] = {s.pass_.blocks_run(), s.pass_.sphere_blocks_run()};  // (summary.json's path)
    comm_.sum(blocks, 2);
    if (!comm_.root()) return;
    assemble(s, all, refs, whole);
    whole.pass_.set_blocks_run(blocks[0], blocks[1]);
}

template <int Dim>
void Domain<Dim>::gather_alone(const Solver<Dim>& s, Solver<Dim>& whole) {
    std::optional<std::vector<Reference>> refs;
    if (s.periodic_.any && !s.neighbors_.stale(s.bodies_)) {
        std::string mine;
        own_references(s, mine);
        refs = parse_references({mine});
    }
    assemble(s, {own_packages(s)}, refs, whole);
}

template <int Dim>
std::string Domain<Dim>::own_packages(const Solver<Dim>& s) {
    const auto& B = s.bodies_;
    const BodySprings springs = springs_by_body(s);
    std::string mine;
    for (int b = 0; b < B.n_bodies(); ++b)
        if (B.fixed[b] < 2)  // (owned here since the last share, wherever it has moved since)
            pack(s, b, true, 0.0, springs, mine);  // (a gathered state lists afresh)
    return mine;
}

template <int Dim>
void Domain<Dim>::assemble(const Solver<Dim>& s, const std::vector<std::string>& all,
                           const std::optional<std::vector<Reference>>& refs, Solver<Dim>& whole) {
    std::vector<std::pair<int, std::string_view>> packages;  // (id, package after its length)
    for (const std::string& in : all)
        for (std::size_t pos = 0; pos < in.size();) {
            std::size_t at = pos;
            const auto bytes = detail::get_raw<std::uint32_t>(in, at);
            packages.push_back({detail::get_raw<int>(in, at), std::string_view(in).substr(pos + sizeof bytes, bytes)});
            pos += sizeof bytes + bytes;
        }
    std::sort(packages.begin(), packages.end(), [](const auto& a, const auto& c) { return a.first < c.first; });
    clear_bodies(whole);
    std::vector<PairSpring> ps;
    std::vector<WallSpring> ws;
    std::vector<double> skins;
    for (const auto& [id, in] : packages) {
        std::size_t pos = 0;
        unpack(whole, in, pos, skins, ps, ws);
    }
    whole.t_ = s.t_, whole.steps_ = s.steps_, whole.next_id_ = s.next_id_;
    whole.neighbors_.n_builds = s.neighbors_.n_builds;  // (the share-out's build counts none: build_at_reference)
    whole.has_capsules_ = s.has_capsules_;  // (every process adds every poured body: capsules poured count too)
    // The box (a pressure control moves it, a shear its images), and the springs, as one
    // process's lists before a rebuild: what a checkpoint holds.
    whole.periodic_ = s.periodic_;
    whole.neighbors_.built_offset = s.neighbors_.built_offset, whole.neighbors_.built_height = s.neighbors_.built_height;
    if (whole.periodic_.any) whole.neighbors_.set_box(whole.periodic_);
    install(whole, ps, ws);
    whole.pass_.forget_lists();
    if (refs)
        set_reference(s, *refs, whole);
    else
        whole.neighbors_.drop_reference(whole.bodies_);
}

template <int Dim>
void Domain<Dim>::own_references(const Solver<Dim>& s, std::string& out) {
    using detail::put_raw;
    const auto& B = s.bodies_;
    const auto& nl = s.neighbors_;
    for (int b = 0; b < B.n_bodies(); ++b)
        if (B.fixed[b] < 2)
            put_raw(out, B.id[b]), put_raw(out, nl.built_positions()[b]), put_raw(out, nl.built_axes()[b]),
                put_raw(out, nl.half_skins()[b]);
}

template <int Dim>
std::vector<typename Domain<Dim>::Reference> Domain<Dim>::parse_references(const std::vector<std::string>& all) {
    using detail::get_raw;
    std::vector<Reference> refs;
    for (const std::string& in : all)
        for (std::size_t pos = 0; pos < in.size();) {
            Reference r;
            r.id = get_raw<int>(in, pos), r.x = get_raw<Vec>(in, pos), r.a = get_raw<Vec>(in, pos);
            r.h = get_raw<double>(in, pos);
            refs.push_back(r);
        }
    std::sort(refs.begin(), refs.end(), [](const Reference& p, const Reference& q) { return p.id < q.id; });
    return refs;
}

template <int Dim>
std::optional<std::vector<typename Domain<Dim>::Reference>> Domain<Dim>::gather_reference(const Solver<Dim>& s) const {
    // Every process built its lists at the same step: each owner's pose and half skin of its
    // bodies there, and that build's box and time, let a restart build those lists again (a
    // stale list anywhere: the next step rebuilds, and so does the restart's first). Only a
    // periodic box needs them: elsewhere the bits do not follow the rebuilds, and a restart
    // rebuilds at its first step (one process, which lists a poured body without a rebuild,
    // and several, which rebuild for it, then save the same).
    const bool stale = !s.periodic_.any || comm_.any(s.neighbors_.stale(s.bodies_));
    std::string mine;
    if (!stale) own_references(s, mine);
    const auto all = comm_.gather(mine);
    if (!comm_.root() || stale) return std::nullopt;
    return parse_references(all);
}

template <int Dim>
void Domain<Dim>::set_reference(const Solver<Dim>& s, const std::vector<Reference>& refs, Solver<Dim>& whole) {
    const auto& W = whole.bodies_;
    if (static_cast<int>(refs.size()) != W.n_bodies())
        throw std::logic_error(fmt::format("{} build references gathered for {} bodies", refs.size(), W.n_bodies()));
    std::vector<Vec> x, a;
    std::vector<double> h;
    for (int b = 0; b < W.n_bodies(); ++b) {
        if (refs[b].id != W.id[b]) throw std::logic_error(fmt::format("build reference of body {} missing", W.id[b]));
        x.push_back(refs[b].x), a.push_back(refs[b].a), h.push_back(refs[b].h);
    }
    whole.neighbors_.built_hi = s.neighbors_.built_hi, whole.neighbors_.built_t = s.neighbors_.built_t;
    whole.neighbors_.set_reference(W, std::move(x), std::move(a), std::move(h));
}

template <int Dim>
void Domain<Dim>::refresh(Solver<Dim>& s) {
    using detail::get_raw;
    using detail::put_raw;
    auto& B = s.bodies_;
    auto& out = routes_to(ghost_sinks_);
    for (int d : ghost_sinks_) {
        std::string& bytes = out[d];
        for (int b : ghost_to_[d]) {
            put_raw(bytes, B.id[b]);  // (checked on arrival: the routes must agree)
            put_raw(bytes, B.x[b]), put_raw(bytes, B.q[b]), put_raw(bytes, B.v[b]), put_raw(bytes, B.l[b]);
            put_raw(bytes, B.w[b]), put_raw(bytes, s.v_pred_[b]), put_raw(bytes, s.w_pred_[b]);
            put_raw(bytes, s.speed_bound_[b]), put_raw(bytes, s.spin_bound_[b]);
        }
    }
    comm_.exchange_with(ghost_sinks_, out, ghost_sources_, route_in_);
    std::size_t heard = 0;
    for (int source : ghost_sources_) {
        const std::string& bytes = route_in_[source];
        heard += ghost_from_[source].size();
        std::size_t pos = 0;
        if (bytes.size() != ghost_from_[source].size() * (sizeof(int) + record_bytes()))
            throw std::logic_error(fmt::format("process {}: {} bytes of ghosts from process {}, expected {} ghosts",
                                               comm_.rank(), bytes.size(), source, ghost_from_[source].size()));
        for (int b : ghost_from_[source]) {
            if (get_raw<int>(bytes, pos) != B.id[b])
                throw std::logic_error(fmt::format("process {}: ghost {} from process {} out of order", comm_.rank(),
                                                   B.id[b], source));
            B.x[b] = get_raw<Vec>(bytes, pos), B.q[b] = get_raw<typename S::Orientation>(bytes, pos);
            B.v[b] = get_raw<Vec>(bytes, pos), B.l[b] = get_raw<typename S::AngVel>(bytes, pos);
            B.w[b] = get_raw<typename S::AngVel>(bytes, pos), s.v_pred_[b] = get_raw<Vec>(bytes, pos);
            s.w_pred_[b] = get_raw<typename S::AngVel>(bytes, pos);
            s.speed_bound_[b] = get_raw<double>(bytes, pos), s.spin_bound_[b] = get_raw<double>(bytes, pos);
            // What the owner's sweep derives from the pose, derived the same way.
            if (B.shape[b].is_sphere()) {
                B.sphere_x[B.first_sphere[b]] = B.x[b];
            } else {
                B.update_inverse_inertia(b);
                B.update_spheres(b);
            }
            s.v_step_[b] = B.v[b], s.w_step_[b] = S::apply(B.inv_inertia_world[b], B.l[b]);
        }
    }
    if (heard != static_cast<std::size_t>(n_ghosts_refreshed()))
        throw std::logic_error(fmt::format("process {}: {} ghosts refreshed of {}", comm_.rank(), heard,
                                           n_ghosts_refreshed()));
}

template <int Dim>
void Domain<Dim>::return_forces(Solver<Dim>& s) {
    using detail::get_raw;
    using detail::put_raw;
    using Sum = typename ForcePass<Dim>::BodySum;
    Sum* const sums = s.pass_.sums();
    // Along the refresh's routes backwards: to each process whose ghosts this one holds, their
    // sums in the order it sent them; from each process holding ghosts of this one's bodies.
    auto& out = routes_to(ghost_sources_);
    for (int r : ghost_sources_)
        for (int b : ghost_from_[r]) put_raw(out[r], sums[b]), sums[b] = Sum::zero();
    comm_.exchange_with(ghost_sources_, out, ghost_sinks_, route_in_);
    for (int source : ghost_sinks_) {
        const std::string& bytes = route_in_[source];
        const auto& owned = ghost_to_[source];
        if (bytes.size() != owned.size() * sizeof(Sum))
            throw std::logic_error(fmt::format("process {}: {} bytes of forces from process {}, expected {} bodies",
                                               comm_.rank(), bytes.size(), source, owned.size()));
        std::size_t pos = 0;
        for (int b : owned) {
            const Sum part = get_raw<Sum>(bytes, pos);  // (exact sums: added in any order, the same bits)
            sums[b].f.add(part.f), sums[b].tq.add(part.tq);
        }
    }
}

}  // namespace rodem
