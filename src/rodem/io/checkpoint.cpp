// SPDX-License-Identifier: MIT
#include "rodem/io/checkpoint.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "rodem/rod_shape.hpp"
#include "rodem/scene/scene.hpp"
#include "rodem/space.hpp"

namespace rodem {

std::uint32_t crc32_of(std::string_view bytes, std::uint32_t crc) {
    // zlib takes at most 4 GiB per call.
    auto c = static_cast<uLong>(crc);
    for (std::size_t at = 0; at < bytes.size();) {
        const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
        c = ::crc32(c, reinterpret_cast<const Bytef*>(bytes.data() + at), static_cast<uInt>(n));
        at += n;
    }
    return static_cast<std::uint32_t>(c);
}

namespace {
constexpr std::string_view magic = "RODEMCKP";
constexpr std::size_t header_bytes = 32;

template <class T>
void put_raw(std::string& s, const T& v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
T get_raw(std::string_view s, std::size_t at) {
    T v;
    std::memcpy(&v, s.data() + at, sizeof(T));
    return v;
}
}  // namespace

std::string seal_checkpoint(int dim, std::string_view payload) {
    std::string s(magic);
    put_raw(s, checkpoint_format);
    put_raw(s, static_cast<std::uint32_t>(dim));
    put_raw(s, static_cast<std::uint64_t>(payload.size()));
    put_raw(s, crc32_of(payload));
    put_raw(s, crc32_of(s));
    s += payload;
    return s;
}

std::string unseal_checkpoint(std::string_view file, int dim, const std::string& path) {
    auto bad = [&](const std::string& why) { throw SceneError(path + ": " + why); };
    if (file.size() >= 8 && file.substr(0, 8) == "RODEMCK1")
        bad("checkpoint of an older format (RODEMCK1, without checksums): it cannot be continued by this version; "
            "rerun from the start");
    if (file.size() < header_bytes) bad(fmt::format("not a rodem checkpoint (only {} bytes)", file.size()));
    if (file.substr(0, 8) != magic) bad("not a rodem checkpoint (bad magic)");
    if (get_raw<std::uint32_t>(file, 28) != crc32_of(file.substr(0, 28)))
        bad("corrupt checkpoint: the header's checksum does not match");
    const auto version = get_raw<std::uint32_t>(file, 8);
    if (version != checkpoint_format)
        bad(fmt::format("checkpoint format {} is not the format {} of this version; rerun from the start", version,
                        checkpoint_format));
    const auto file_dim = get_raw<std::uint32_t>(file, 12);
    if (static_cast<int>(file_dim) != dim) bad(fmt::format("checkpoint is {}D, the scene is {}D", file_dim, dim));
    const auto size = get_raw<std::uint64_t>(file, 16);
    if (size != file.size() - header_bytes)
        bad(fmt::format("truncated or corrupt checkpoint: {} payload bytes announced, {} present", size,
                        file.size() - header_bytes));
    const std::string_view payload = file.substr(header_bytes);
    if (get_raw<std::uint32_t>(file, 24) != crc32_of(payload)) bad("corrupt checkpoint: the checksum does not match");
    return std::string(payload);
}

std::string read_checkpoint(const std::string& path, int dim) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw SceneError(path + ": cannot open the checkpoint: " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) throw SceneError(path + ": not a regular file (give a checkpoint file, DIR/checkpoints/t_*.ckpt)");
    if (static_cast<std::uint64_t>(st.st_size) > checkpoint_max_bytes)
        throw SceneError(fmt::format("{}: {} bytes: larger than any checkpoint", path, st.st_size));
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
    if (!f) throw SceneError(path + ": cannot open the checkpoint: " + std::strerror(errno));
    std::string bytes(static_cast<std::size_t>(st.st_size), '\0');
    if (!bytes.empty() && std::fread(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
        throw SceneError(path + ": cannot read the checkpoint: " +
                         (std::ferror(f.get()) ? std::strerror(errno) : "it shrank while it was read"));
    if (std::fgetc(f.get()) != EOF) throw SceneError(path + ": the checkpoint changed while it was read");
    return unseal_checkpoint(bytes, dim, path);
}

namespace {

/// Walks the state bytes; every read is checked against what is left, every count before any
/// allocation. Errors are thrown as the problem text (std::string).
struct Walk {
    std::string_view b;
    std::size_t pos = 0;
    void need(std::uint64_t n) const {
        if (n > b.size() - pos) throw std::string("truncated or corrupt solver state");
    }
    template <class T>
    T get() {
        need(sizeof(T));
        T v;
        std::memcpy(static_cast<void*>(&v), b.data() + pos, sizeof(T));
        pos += sizeof(T);
        return v;
    }
    /// A length-prefixed array of T, as ByteWriter::put(vector) writes it.
    template <class T>
    std::vector<T> array() {
        const auto n = get<std::uint64_t>();
        need(n > (b.size() - pos) / sizeof(T) ? ~std::uint64_t{0} : n * sizeof(T));
        std::vector<T> v(n);
        if (n) std::memcpy(static_cast<void*>(v.data()), b.data() + pos, n * sizeof(T));
        pos += n * sizeof(T);
        return v;
    }
    /// A count of records of `record` bytes each that must fit in what is left.
    std::uint64_t count(std::size_t record) {
        const auto n = get<std::uint64_t>();
        need(n > (b.size() - pos) / record ? ~std::uint64_t{0} : n * record);
        return n;
    }
};

[[noreturn]] void fail(const std::string& what) { throw std::string(what); }

template <class V>
void expect_size(const V& v, std::size_t n, const char* what) {
    if (v.size() != n) fail(fmt::format("solver state: {} has {} entries for {}", what, v.size(), n));
}

template <class V>
bool finite(const V& v) {
    if constexpr (std::is_arithmetic_v<V>)
        return std::isfinite(static_cast<double>(v));
    else
        return v.allFinite();
}

template <class V>
void expect_finite(const std::vector<V>& v, const char* what) {
    for (const auto& e : v)
        if (!finite(e)) fail(fmt::format("solver state: non-finite {}", what));
}

/// A block boundary array: starts at 0, never decreases, ends at `end`.
/// Block bounds: from 0 up to `end` (up to at most `end` when `or_less`: bodies added since the
/// build are in no block yet).
void expect_bounds(const std::vector<int>& f, std::size_t blocks, long end, const char* what, bool or_less = false) {
    expect_size(f, blocks, what);
    if (f.empty()) return;
    if (f.front() != 0 || f.back() > end || (!or_less && f.back() != end)) fail(fmt::format("solver state: bad {}", what));
    for (std::size_t k = 1; k < f.size(); ++k)
        if (f[k] < f[k - 1]) fail(fmt::format("solver state: bad {}", what));
}

struct PairRecord {
    int i, j, bi, bj, image, slot;
};

/// Reads one pair list and one wall list; wall contacts are checked here, pairs by check_pairs
/// (which needs to know whether the lists are stale).
template <int Dim>
std::vector<PairRecord> read_lists(Walk& w, long n_spheres, int n_walls, long& n_wall) {
    using Vec = typename Space<Dim>::Vec;
    std::vector<PairRecord> pairs(w.count(6 * sizeof(int) + 2 * sizeof(Vec)));
    for (auto& p : pairs) {
        p.i = w.get<int>(), p.j = w.get<int>();
        const Vec xi = w.get<Vec>(), xi2 = w.get<Vec>();
        p.bi = w.get<int>(), p.bj = w.get<int>(), p.image = w.get<int>(), p.slot = w.get<int>();
        if (!xi.allFinite() || !xi2.allFinite()) fail("solver state: a contact is corrupt");
    }
    n_wall = static_cast<long>(w.count(2 * sizeof(int) + 2 * sizeof(Vec)));
    for (long m = 0; m < n_wall; ++m) {
        const int sphere = w.get<int>(), wall = w.get<int>();
        const Vec xi = w.get<Vec>(), xi2 = w.get<Vec>();
        if (sphere < 0 || sphere >= n_spheres || wall < 0 || wall >= n_walls || !xi.allFinite() || !xi2.allFinite())
            fail("solver state: a wall contact refers to a sphere or wall that does not exist");
    }
    return pairs;
}

/// Sphere indices always in range; while the lists are current (not stale) also their bodies,
/// images and boundary slots (stale lists only carry springs to the next build).
template <int Dim>
void check_pairs(const std::vector<PairRecord>& pairs, const std::vector<int>& sphere_body, bool stale, bool extra,
                 long n_slots) {
    const long ns = static_cast<long>(sphere_body.size());
    for (const auto& p : pairs) {
        if (p.i < 0 || p.j < 0 || p.i >= ns || p.j >= ns)
            fail("solver state: a contact refers to a sphere that does not exist");
        if (p.image < 0 || p.image >= Space<Dim>::n_images || (extra && p.image != 0))
            fail("solver state: a contact is corrupt");
        if (stale) continue;
        if (p.bi != sphere_body[p.i] || p.bj != sphere_body[p.j] || p.slot < -1 || p.slot >= n_slots)
            fail("solver state: a contact refers to a body or slot that does not exist");
    }
}

/// The bodies' shapes, field by field, each checked.
std::vector<RodShape> read_shapes(Walk& w, std::size_t n) {
    const std::uint64_t n_shapes = w.count(sizeof(int) + 3 * sizeof(double));
    if (n_shapes != n) fail("solver state: shapes do not match the bodies");
    std::vector<RodShape> shapes(n);
    for (auto& sh : shapes) {
        sh.N = w.get<int>(), sh.d = w.get<double>(), sh.s = w.get<double>(), sh.L_core = w.get<double>();
        if (sh.N < 1 || !(sh.d > 0.0) || !std::isfinite(sh.d) || !(sh.s >= 0.0) || !(sh.s <= sh.d) ||
            !(sh.L_core >= 0.0) || !std::isfinite(sh.L_core) || (sh.N > 1 && !(sh.s > 0.0)))
            fail("solver state: a body has a bad shape");
    }
    return shapes;
}

/// The list of mobile bodies is the bodies not fixed, in order.
template <class Flags, class List>
void check_mobile(const Flags& fixed, const List& mobile, std::size_t n) {
    std::size_t k = 0;
    for (std::size_t b = 0; b < n; ++b) {
        if (fixed[b] != 0 && fixed[b] != 1) fail("solver state: bad fixed flag");
        if (!fixed[b]) {
            if (k >= mobile.size() || mobile[k] != static_cast<int>(b)) fail("solver state: bad list of mobile bodies");
            ++k;
        }
    }
    if (k != mobile.size()) fail("solver state: bad list of mobile bodies");
}

/// Spread: the neighbour grid indexes cells of the smallest diameter.
template <int Dim, class Points>
void check_spread(const std::vector<RodShape>& shapes, const Points& sphere_x, const Points& x) {
    using Vec = typename Space<Dim>::Vec;
    double d_min = 1e300, cells = 1.0;
    for (const auto& shape : shapes) d_min = std::min(d_min, shape.d);
    if (!sphere_x.empty()) {
        Vec lo = sphere_x[0], hi = sphere_x[0];
        for (const auto& p : sphere_x) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        for (const auto& p : x) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        for (int a = 0; a < Dim; ++a) cells *= (hi[a] - lo[a]) / d_min + 1.0;
    }
    if (!(cells <= 1e15)) fail("solver state: the bodies are spread beyond the neighbour grid");
}

/// Per body: a bound on its speed after the next half kick (without the external load) [m/s],
/// its diameter [m] and mass [kg].
struct Motion {
    double v, d, m;
};

template <int Dim>
void check_bodies(Walk& w, int n_materials, StateFacts& facts, std::vector<int>& sphere_body,
                  std::vector<Motion>& speeds) {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    const auto id = w.array<int>();
    const std::size_t n = id.size();
    const auto x = w.array<Vec>(), v = w.array<Vec>();
    const auto q = w.array<typename S::Orientation>();
    const auto l = w.array<typename S::AngVel>(), om = w.array<typename S::AngVel>();
    const auto f = w.array<Vec>();
    const auto tq = w.array<typename S::AngVel>();
    const auto mass = w.array<double>(), inv_mass = w.array<double>();
    const auto inertia = w.array<typename S::Inertia>();
    const auto inv_inertia = w.array<typename S::InvInertiaWorld>();
    expect_size(x, n, "positions"), expect_size(v, n, "velocities"), expect_size(q, n, "orientations");
    expect_size(l, n, "angular momenta"), expect_size(om, n, "angular velocities"), expect_size(f, n, "forces");
    expect_size(tq, n, "torques"), expect_size(mass, n, "masses"), expect_size(inv_mass, n, "inverse masses");
    expect_size(inertia, n, "inertias"), expect_size(inv_inertia, n, "inverse inertias");
    expect_finite(x, "position"), expect_finite(v, "velocity"), expect_finite(l, "angular momentum");
    expect_finite(f, "force"), expect_finite(tq, "torque"), expect_finite(inv_inertia, "inertia");
    for (std::size_t b = 0; b < n; ++b) {
        if (!(mass[b] > 0.0) || !std::isfinite(mass[b]) || !finite(inertia[b]) || !(inv_mass[b] >= 0.0) ||
            !std::isfinite(inv_mass[b]))
            fail("solver state: a body has a bad mass or inertia");
        if (!S::valid_frame(q[b], inertia[b])) fail("solver state: bad orientation or inertia");
    }
    const std::vector<RodShape> shapes = read_shapes(w, n);
    // (In the order of Bodies::each_body_field, then the sphere ranges and the mobile list.)
    const auto material = w.array<int>();
    const auto fixed = w.array<char>();
    const auto axis = w.array<Vec>();
    const auto first = w.array<int>();
    const auto mobile = w.array<int>();
    expect_size(material, n, "materials"), expect_size(fixed, n, "fixed flags"), expect_size(first, n + 1, "sphere ranges");
    // The derived quantities are what the solver derives: inverse mass, world inverse inertia.
    for (std::size_t b = 0; b < n; ++b) {
        const bool fx = fixed[b] != 0;
        const auto ii = S::inv_inertia_world(q[b], inertia[b]);
        const double err = S::max_abs(inv_inertia[b] - ii), scale = S::max_abs(ii);
        if (!fx && (std::abs(inv_mass[b] * mass[b] - 1.0) > 1e-9 || !(err <= 1e-6 * scale)))
            fail("solver state: a body's inverse mass or inertia does not match its mass or inertia");
        if (fx && inv_mass[b] != 0.0) fail("solver state: a fixed body has an inverse mass");
    }
    expect_size(axis, n, "axes"), expect_finite(axis, "axis");
    for (int m : material)
        if (m < 0 || m >= n_materials) fail("solver state refers to a material the scene lacks");
    if (first[0] != 0) fail("solver state: bad sphere ranges");
    for (std::size_t b = 0; b < n; ++b)
        if (first[b + 1] <= first[b]) fail("solver state: bad sphere ranges");
    check_mobile(fixed, mobile, n);
    const auto sx = w.array<Vec>();
    const std::size_t ns = sx.size();
    if (static_cast<std::size_t>(first[n]) != ns) fail("solver state: spheres do not match the bodies");
    const auto sr = w.array<double>(), so = w.array<double>(), sh = w.array<double>();
    sphere_body = w.array<int>();
    expect_size(sr, ns, "sphere radii"), expect_size(so, ns, "sphere offsets"), expect_size(sh, ns, "sphere lengths");
    expect_size(sphere_body, ns, "sphere bodies");
    expect_finite(sx, "sphere position"), expect_finite(so, "sphere offset"), expect_finite(sh, "sphere length");
    // The spheres are what the shapes make (the solver places them so, to the bit).
    for (std::size_t b = 0; b < n; ++b) {
        const RodShape& shape = shapes[b];
        if (first[b + 1] - first[b] != shape.N) fail("solver state: a body's spheres do not match its shape");
        for (int s = first[b]; s < first[b + 1]; ++s)
            if (sphere_body[s] != static_cast<int>(b) || sr[s] != shape.r() || so[s] != shape.offset(s - first[b]) ||
                sh[s] != 0.5 * shape.L_core)
                fail("solver state: a sphere does not match its body");
    }
    check_spread<Dim>(shapes, sx, x);
    facts.n_bodies = static_cast<long>(n), facts.n_spheres = static_cast<long>(ns);
    speeds.resize(n);
    for (std::size_t b = 0; b < n; ++b)
        speeds[b] = {v[b].norm() + facts.dt * f[b].norm() / mass[b], shapes[b].d, mass[b]};
}

/// The periodic box (Solver::save_state): bounds, Lees-Edwards offsets, wrap counts.
template <int Dim>
void check_box(Walk& w, long n) {
    using Vec = typename Space<Dim>::Vec;
    const Vec lo = w.get<Vec>(), hi = w.get<Vec>();
    const double offset = w.get<double>(), turns = w.get<double>(), built_offset = w.get<double>(),
                 built_height = w.get<double>();
    if (!lo.allFinite() || !hi.allFinite() || !std::isfinite(offset) || !std::isfinite(turns) ||
        !std::isfinite(built_offset) || !std::isfinite(built_height))
        fail("solver state: bad periodic box");
    const auto unwrap = w.array<Vec>();
    expect_size(unwrap, n, "wrap counts");
    expect_finite(unwrap, "wrap count");
}

/// The neighbour lists (NeighborList::save): the pairs and wall contacts, those of bodies added
/// since the build, the build's positions and skins, the blocks and slots.
template <int Dim>
void check_neighbor_state(Walk& w, const StateFacts& facts, int n_walls, const std::vector<int>& sphere_body) {
    using Vec = typename Space<Dim>::Vec;
    const long n = facts.n_bodies;
    long n_wall = 0, n_extra_wall = 0;
    const auto pairs = read_lists<Dim>(w, facts.n_spheres, n_walls, n_wall);
    const auto extras = read_lists<Dim>(w, facts.n_spheres, n_walls, n_extra_wall);
    const int built_spheres = w.get<int>();
    if (built_spheres < -1 || built_spheres > facts.n_spheres) fail("solver state: bad neighbour list");
    const auto built_x = w.array<Vec>(), built_a = w.array<Vec>();
    const auto reach = w.array<double>(), half_skin = w.array<double>();
    if ((!built_x.empty() && (built_x.size() != static_cast<std::size_t>(n) || reach.size() != built_x.size())) ||
        built_a.size() != built_x.size() || half_skin.size() != reach.size())
        fail("solver state: bad neighbour list");
    expect_finite(built_x, "build position"), expect_finite(built_a, "build axis"), expect_finite(reach, "reach");
    const auto bb = w.array<int>(), bp = w.array<int>(), bw = w.array<int>(), bs = w.array<int>();
    const auto slot_body = w.array<int>();
    const char stale = w.get<char>();
    if (stale != 0 && stale != 1) fail("solver state: bad neighbour list");
    const Vec built_hi = w.get<Vec>();
    const double built_t = w.get<double>();
    const char springs_only = w.get<char>();
    if (!built_hi.allFinite() || !std::isfinite(built_t) || (springs_only != 0 && springs_only != 1) ||
        (springs_only && (built_x.size() != static_cast<std::size_t>(n) || !bb.empty())))
        fail("solver state: bad build reference");
    const long n_slots = static_cast<long>(slot_body.size());
    check_pairs<Dim>(pairs, sphere_body, stale, false, n_slots);
    check_pairs<Dim>(extras, sphere_body, stale, true, n_slots);
    if (!stale) {
        const std::size_t blocks = bb.size();
        expect_bounds(bb, blocks, n, "neighbour blocks", true);
        expect_bounds(bp, blocks, static_cast<long>(pairs.size()), "neighbour blocks");
        expect_bounds(bw, blocks, n_wall, "neighbour blocks");
        expect_bounds(bs, blocks, n_slots, "neighbour blocks");
        if (blocks == 0 && (!pairs.empty() || n_wall || n_slots)) fail("solver state: bad neighbour blocks");
        for (int b : slot_body)
            if (b < 0 || b >= n) fail("solver state: bad neighbour slots");
    }
}

}  // namespace

template <int Dim>
std::string check_state(std::string_view bytes, int n_materials, int n_walls, StateFacts& facts) {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    try {
        if (bytes.substr(0, 8) != "RODEMST7") fail("solver state of an unknown format");
        Walk w{bytes, 8};
        if (w.get<int>() != Dim) fail("solver state of the other dimension");
        facts.time = w.get<double>(), facts.dt = w.get<double>(), facts.steps = w.get<long>();
        const int next_id = w.get<int>();
        const Vec g = w.get<Vec>();
        if (!(facts.time >= 0.0) || !std::isfinite(facts.time) || !(facts.dt > 0.0) || !std::isfinite(facts.dt) ||
            facts.steps < 0 || next_id < 0 || !g.allFinite())
            fail("solver state: bad time, step or gravity");
        for (int a = 0; a < Dim; ++a) facts.gravity[a] = g[a];
        std::vector<int> sphere_body;
        const std::size_t at_bodies = w.pos;
        std::vector<Motion> speeds;
        check_bodies<Dim>(w, n_materials, facts, sphere_body, speeds);
        {
            Walk ids{bytes, at_bodies};  // ids: unique, below the next one
            std::vector<int> id = ids.array<int>();
            std::sort(id.begin(), id.end());
            for (std::size_t k = 0; k < id.size(); ++k)
                if (id[k] < 0 || id[k] >= next_id || (k && id[k] == id[k - 1])) fail("solver state: bad body ids");
        }
        const long n = facts.n_bodies;
        const char capsules = w.get<char>();
        if (capsules != 0 && capsules != 1) fail("solver state: bad capsule flag");
        expect_size(w.array<Vec>(), n, "predicted velocities");
        expect_size(w.array<typename S::AngVel>(), n, "predicted angular velocities");
        const auto ext = w.array<Vec>();
        expect_size(ext, n, "external forces");
        expect_finite(ext, "external force");
        // A body crossing a thousand diameters in a step is no state a stable run reaches (and
        // would overflow the neighbour grid's indices).
        for (long b = 0; b < n; ++b) {
            const auto& mo = speeds[b];
            if (!((mo.v + facts.dt * ext[b].norm() / mo.m) * facts.dt <= 1e3 * mo.d))
                fail("solver state: a body moves more than a thousand diameters per step");
        }
        expect_size(w.array<typename S::AngVel>(), n, "external torques");
        check_box<Dim>(w, n);
        check_neighbor_state<Dim>(w, facts, n_walls, sphere_body);
        if (w.pos != bytes.size()) fail("solver state has trailing bytes");
    } catch (const std::string& why) {
        return why;
    }
    return "";
}

template std::string check_state<2>(std::string_view, int, int, StateFacts&);
template std::string check_state<3>(std::string_view, int, int, StateFacts&);

}  // namespace rodem
