// SPDX-License-Identifier: MIT
// The parallel room on however many ranks it is started with (one in the serial build, or
// without mpirun): every expected value is computed for comm.size() ranks. Every rank runs every
// test; the checks do not throw, so that no rank leaves a collective the others are in.
#define BOOST_TEST_MODULE parallel
#define BOOST_TEST_NO_MAIN
#define BOOST_TEST_ALTERNATIVE_INIT_API
#include <boost/mpl/list.hpp>
#include <boost/test/included/unit_test.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "rodem/parallel/comm.hpp"
#include "rodem/parallel/partition.hpp"

using rodem::parallel::Comm;
using rodem::parallel::int128;
using rodem::parallel::Partition;

namespace {

__extension__ typedef unsigned __int128 uint128;

int128 pow2(int k) { return static_cast<int128>(1) << k; }

/// Whether all ranks hold the same bytes.
bool same_everywhere(Comm& c, const std::string& bytes) {
    for (const std::string& s : c.all_gather(bytes))
        if (s != bytes) return false;
    return true;
}

template <class T>
std::string bytes_of(const std::vector<T>& v) {
    std::string s(v.size() * sizeof(T), '\0');
    if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
    return s;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(comm)

BOOST_AUTO_TEST_CASE(world) {
    Comm& c = Comm::world();
    BOOST_TEST(&Comm::world() == &c);
    BOOST_TEST(c.size() >= 1);
    BOOST_TEST((c.rank() >= 0 && c.rank() < c.size()));
    BOOST_TEST(c.root() == (c.rank() == 0));
    BOOST_TEST(std::string(Comm::features()) == (RODEM_PARALLEL_MPI ? "MPI" : ""));
    if (const char* expected = std::getenv("RODEM_EXPECT_RANKS")) BOOST_TEST(c.size() == std::atoi(expected));
}

BOOST_AUTO_TEST_CASE(reductions) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    BOOST_TEST(c.max(1.5 * r - 7.0) == 1.5 * (n - 1) - 7.0);
    BOOST_TEST(c.min(1.5 * r - 7.0) == -7.0);
    BOOST_TEST(std::isnan(c.max(r == n - 1 ? std::nan("") : 1.0)));
    BOOST_TEST(std::isnan(c.min(r == n - 1 ? std::nan("") : 1.0)));
    BOOST_TEST(std::signbit(c.max(r == 0 ? -0.0 : 0.0)) == (n == 1));
    BOOST_TEST(std::signbit(c.min(r == n - 1 ? -0.0 : 0.0)));
    BOOST_TEST(c.sum(static_cast<long>(r + 1)) == static_cast<long>(n) * (n + 1) / 2);
    BOOST_TEST(c.sum(r == 0 ? 4000000000L : 0L) == 4000000000L);
    BOOST_TEST(c.any(r == n - 1));
    BOOST_TEST(!c.any(false));
    BOOST_TEST(c.any(true));
    long v[3] = {10L * r, 1, -r};
    c.sum(v, 3);
    BOOST_TEST(v[0] == 10L * n * (n - 1) / 2);
    BOOST_TEST(v[1] == n);
    BOOST_TEST(v[2] == -static_cast<long>(n) * (n - 1) / 2);
    c.sum(static_cast<long*>(nullptr), 0);
}

BOOST_AUTO_TEST_CASE(int128_sum_is_exact) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    // Near 2^100 with both signs (a double keeps 53 bits: the units would be lost); near 2^126,
    // where two ranks' values overflow together and only the total fits; carries across bit 64.
    const auto value = [](int k, int i) -> int128 {
        const int128 sign = k % 2 == 0 ? 1 : -1;
        if (i == 0) return sign * (pow2(100) + 3 * k + 1);
        if (i == 1) return sign * (pow2(126) + pow2(125) + k);
        if (i == 2) return (pow2(64) - 1) * (k + 1);
        return -pow2(100) * k - 1;
    };
    int128 v[4];
    for (int i = 0; i < 4; ++i) v[i] = value(r, i);
    c.sum(v, 4);
    for (int i = 0; i < 4; ++i) {
        uint128 expected = 0;  // wraps like the reduction: exact when the total fits
        for (int k = 0; k < n; ++k) expected += static_cast<uint128>(value(k, i));
        BOOST_TEST((static_cast<uint128>(v[i]) == expected), "element " << i);
    }
    // Two ranks' +(2^126 + 2^125) overflow; the odd rank's minus brings the total back.
    BOOST_TEST((n % 2 == 1 || v[1] == -static_cast<int128>(n / 2)));
    BOOST_TEST(same_everywhere(c, std::string(reinterpret_cast<const char*>(v), sizeof v)));
}

BOOST_AUTO_TEST_CASE(max_loc_ties) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    BOOST_TEST((c.max_loc(5.0, 100 - r) == std::pair<double, long>(5.0, 100 - (n - 1))));
    BOOST_TEST((c.max_loc(r % 2 == 0 ? 3.0 : 1.0, r + 7) == std::pair<double, long>(3.0, 7)));
    BOOST_TEST((c.max_loc(-1.0 * r, 50 - r) == std::pair<double, long>(0.0, 50)));
    BOOST_TEST((c.max_loc(r == 0 ? -0.0 : 0.0, r).second == 0));
    const auto nan = c.max_loc(r == n - 1 ? std::nan("") : 1e300, r);
    BOOST_TEST(std::isnan(nan.first));
    BOOST_TEST(nan.second == n - 1);
    BOOST_TEST((c.max_loc(1.0, 1L << 40) == std::pair<double, long>(1.0, 1L << 40)));
}

BOOST_AUTO_TEST_CASE(broadcast_and_gather) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    const auto text = [](int k) { return std::string("rank ") + std::to_string(k) + std::string(1, '\0') + "x"; };
    std::string b = text(r);
    c.broadcast(b, n - 1);
    BOOST_TEST(b == text(n - 1));
    std::string e = r == 0 ? "" : "junk";
    c.broadcast(e);
    BOOST_TEST(e.empty());
    BOOST_CHECK_THROW(c.broadcast(e, n), std::out_of_range);
    const std::string mine(static_cast<std::size_t>(r), static_cast<char>('a' + r));  // rank 0's: empty
    const auto g = c.gather(mine, n - 1);
    BOOST_TEST(g.size() == (r == n - 1 ? static_cast<std::size_t>(n) : 0u));
    for (std::size_t k = 0; k < g.size(); ++k) BOOST_TEST(g[k] == std::string(k, static_cast<char>('a' + k)));
    const auto all = c.all_gather(mine);
    BOOST_TEST(all.size() == static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < all.size(); ++k) BOOST_TEST(all[k] == std::string(k, static_cast<char>('a' + k)));
    BOOST_CHECK_THROW(c.gather(mine, -1), std::out_of_range);
}

BOOST_AUTO_TEST_CASE(traffic) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    c.reset_traffic();
    BOOST_TEST(c.bytes_sent() == 0);
    c.all_gather(std::string(10, 'x'));
    BOOST_TEST(c.messages_sent() == n - 1);
    BOOST_TEST(c.bytes_sent() == 10L * (n - 1));
    c.reset_traffic();
    c.gather(std::string(7, 'x'));
    BOOST_TEST(c.messages_sent() == (r == 0 ? 0 : 1));
    BOOST_TEST(c.bytes_sent() == (r == 0 ? 0 : 7));
    c.reset_traffic();
    c.exchange({{(r + 1) % n, std::string(5, 'x')}, {r, std::string(9, 'y')}});
    BOOST_TEST(c.messages_sent() == (n > 1 ? 1 : 0));
    BOOST_TEST(c.bytes_sent() >= 5 * c.messages_sent());  // with the block's lengths
    c.reset_traffic();
    c.max(1.0);
    BOOST_TEST(c.messages_sent() == 0);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(exchange)

BOOST_AUTO_TEST_CASE(ring) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    const int prev = (r + n - 1) % n;
    const auto in = c.exchange({{(r + 1) % n, "from " + std::to_string(r)}});
    BOOST_TEST(in.size() == 1u);
    if (in.size() == 1) {
        BOOST_TEST(in[0].first == prev);
        BOOST_TEST(in[0].second == "from " + std::to_string(prev));
    }
    // Large enough for MPI's rendezvous protocol.
    const std::string big(3 << 20, static_cast<char>('A' + r));
    const auto in_big = c.exchange({{(r + 1) % n, big}});
    BOOST_TEST(in_big.size() == 1u);
    if (in_big.size() == 1) BOOST_TEST((in_big[0].second == std::string(3 << 20, static_cast<char>('A' + prev))));
}

BOOST_AUTO_TEST_CASE(all_to_all) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    const auto text = [](int from, int to, int i) {
        return i == 1 ? std::string() : std::to_string(from) + ">" + std::to_string(to) + "#" + std::to_string(i);
    };
    std::vector<Comm::Message> out;
    for (int i = 0; i < 3; ++i)  // interleaved destinations: the per-source order still holds
        for (int d = n - 1; d >= 0; --d) out.emplace_back(d, text(r, d, i));
    const auto in = c.exchange(out);
    BOOST_TEST(in.size() == static_cast<std::size_t>(3 * n));
    std::vector<Comm::Message> expected;
    for (int s = 0; s < n; ++s)
        for (int i = 0; i < 3; ++i) expected.emplace_back(s, text(s, r, i));
    BOOST_TEST((in == expected));
}

BOOST_AUTO_TEST_CASE(self_and_empty) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    const std::vector<Comm::Message> mine = {{r, "one"}, {r, ""}, {r, "three"}};
    BOOST_TEST((c.exchange(mine) == mine));
    BOOST_TEST(c.exchange({}).empty());
    // Sparse: only rank 0 speaks, to the last rank.
    std::vector<Comm::Message> out;
    if (r == 0) out.emplace_back(n - 1, "hello");
    const auto in = c.exchange(out);
    BOOST_TEST(in.size() == (r == n - 1 ? 1u : 0u));
    if (!in.empty()) BOOST_TEST((in[0] == Comm::Message(0, "hello")));
    BOOST_CHECK_THROW(c.exchange({{n, "x"}}), std::out_of_range);
    BOOST_CHECK_THROW(c.exchange({{-1, "x"}}), std::out_of_range);
}

BOOST_AUTO_TEST_CASE(between_known_neighbours) {
    // exchange_with: each rank sends to the next and to itself, and hears from the previous and
    // itself (one rank: itself twice over, as a periodic box's own images); an empty message and
    // one large enough for MPI's rendezvous; the buffers keep their capacity from call to call.
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank(), next = (r + 1) % n, prev = (r + n - 1) % n;
    auto ascending = [](int a, int b) { return a < b ? std::vector<int>{a, b} : std::vector<int>{b, a}; };
    const std::vector<int> sinks = next == r ? std::vector<int>{r} : ascending(r, next);
    const std::vector<int> sources = prev == r ? std::vector<int>{r} : ascending(r, prev);
    std::vector<std::string> out(n), in(n);
    bool all_right = true;
    const char* capacity_at = nullptr;
    for (std::size_t size : {std::size_t{5}, std::size_t{0}, std::size_t{3} << 20, std::size_t{7}}) {
        for (int d : sinks) out[d].assign(size, static_cast<char>('A' + r + (d == r ? 10 : 0)));
        c.exchange_with(sinks, out, sources, in);
        for (int s : sources)
            all_right = all_right && in[s] == std::string(size, static_cast<char>('A' + s + (s == r ? 10 : 0)));
        if (size == std::size_t{3} << 20) capacity_at = in[prev].data();
    }
    BOOST_TEST(all_right);
    BOOST_TEST(static_cast<const void*>(in[prev].data()) == static_cast<const void*>(capacity_at));
    BOOST_CHECK_THROW(c.exchange_with({n}, out, {}, in), std::out_of_range);
}

BOOST_AUTO_TEST_CASE(back_to_back) {
    Comm& c = Comm::world();
    const int n = c.size(), r = c.rank();
    bool all_right = true;
    for (int round = 0; round < 50; ++round) {
        const int d = (r + round) % n;
        const auto in = c.exchange({{d, std::string(static_cast<std::size_t>(round), 'r') + std::to_string(r)}});
        const int s = (r - round % n + n) % n;
        all_right = all_right && in.size() == 1 && in[0].first == s &&
                    in[0].second == std::string(static_cast<std::size_t>(round), 'r') + std::to_string(s);
    }
    BOOST_TEST(all_right);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(partition)

namespace {

using Dims = boost::mpl::list<std::integral_constant<int, 2>, std::integral_constant<int, 3>>;

/// A lattice in the unit square or cube, each point's id its index; weight 4 right of the middle
/// when heavy_right, else 1.
template <int Dim>
struct Lattice {
    std::vector<std::array<double, Dim>> points;
    std::vector<double> weights;
    std::vector<long> ids;

    explicit Lattice(bool heavy_right = false) {
        const int m = Dim == 2 ? 40 : 12;
        long count = 1;
        for (int d = 0; d < Dim; ++d) count *= m;
        for (long i = 0; i < count; ++i) {
            std::array<double, Dim> p;
            long k = i;
            for (int d = 0; d < Dim; ++d, k /= m) p[d] = (static_cast<double>(k % m) + 0.5) / m;
            points.push_back(p);
            weights.push_back(heavy_right && p[0] > 0.5 ? 4.0 : 1.0);
            ids.push_back(i);
        }
    }

    /// The share of rank r when points go round-robin (not by place).
    void share(int r, int n, std::vector<std::array<double, Dim>>& p, std::vector<double>& w,
               std::vector<long>& id) const {
        for (std::size_t i = static_cast<std::size_t>(r); i < points.size(); i += static_cast<std::size_t>(n))
            p.push_back(points[i]), w.push_back(weights[i]), id.push_back(ids[i]);
    }
};

template <int Dim>
Partition<Dim> balanced(Comm& c, const Lattice<Dim>& lattice) {
    std::vector<std::array<double, Dim>> p;
    std::vector<double> w;
    std::vector<long> id;
    lattice.share(c.rank(), c.size(), p, w, id);
    Partition<Dim> part;
    part.balance(c, p, w, id);
    return part;
}

template <int Dim>
std::string boxes_of(const Partition<Dim>& part) {
    std::vector<double> v;
    for (int r = 0; r < part.parts(); ++r)
        for (const auto& corner : {part.box_lo(r), part.box_hi(r)}) v.insert(v.end(), corner.begin(), corner.end());
    return bytes_of(v);
}

template <int Dim>
bool in_box(const Partition<Dim>& part, int r, const typename Partition<Dim>::Point& x) {
    for (int d = 0; d < Dim; ++d)
        if (!(part.box_lo(r)[d] < x[d] && x[d] <= part.box_hi(r)[d])) return false;
    return true;
}

/// Every point in exactly one box (lo, hi], its owner's.
template <int Dim>
bool owned_once(const Partition<Dim>& part, int n, const std::vector<typename Partition<Dim>::Point>& points) {
    for (const auto& x : points) {
        const int o = part.owner(x);
        if (o < 0 || o >= n || !in_box(part, o, x)) return false;
        for (int r = 0; r < n; ++r)
            if (r != o && in_box(part, r, x)) return false;
    }
    return true;
}

/// ranks_within: sorted, holds the owner, and exactly the ranks whose box x +- reach meets
/// (boxes that are empty left out).
template <int Dim>
bool within_agrees(const Partition<Dim>& part, int n, const typename Partition<Dim>::Point& x, double reach) {
    std::vector<int> near;
    part.ranks_within(x, reach, near);
    if (!std::is_sorted(near.begin(), near.end()) || std::adjacent_find(near.begin(), near.end()) != near.end())
        return false;
    if (std::find(near.begin(), near.end(), part.owner(x)) == near.end()) return false;
    for (int r = 0; r < n; ++r) {
        bool meets = true;
        for (int d = 0; d < Dim; ++d)
            meets = meets && part.box_lo(r)[d] < part.box_hi(r)[d] && x[d] - reach <= part.box_hi(r)[d] &&
                    x[d] + reach >= part.box_lo(r)[d];
        if (meets != (std::find(near.begin(), near.end(), r) != near.end())) return false;
    }
    return true;
}

}  // namespace

BOOST_AUTO_TEST_CASE_TEMPLATE(before_balance, D, Dims) {
    constexpr int Dim = D::value;
    const Partition<Dim> part;
    std::array<double, Dim> x;
    x.fill(0.3);
    BOOST_TEST(part.parts() == 1);
    BOOST_TEST(part.owner(x) == 0);
    BOOST_TEST(std::isinf(part.box_lo(0)[0]));
    BOOST_TEST(part.box_lo(1)[0] > part.box_hi(1)[0]);  // no box: empty
    std::vector<int> near;
    part.ranks_within(x, 1.0, near);
    BOOST_TEST((near == std::vector<int>{0}));
    std::array<double, Dim> lo{}, hi;
    hi.fill(2.0);
    BOOST_TEST(part.thinnest(lo, hi) == 2.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(lattice, D, Dims) {
    constexpr int Dim = D::value;
    Comm& c = Comm::world();
    const int n = c.size();
    const Lattice<Dim> grid;
    const Partition<Dim> part = balanced(c, grid);
    BOOST_TEST(part.parts() == n);
    BOOST_TEST(same_everywhere(c, boxes_of(part)));
    BOOST_TEST(owned_once(part, n, grid.points));
    std::vector<int> owners;
    double mine = 0.0;
    for (std::size_t i = 0; i < grid.points.size(); ++i) {
        owners.push_back(part.owner(grid.points[i]));
        if (owners.back() == c.rank()) mine += grid.weights[i];
    }
    BOOST_TEST(same_everywhere(c, bytes_of(owners)));
    BOOST_TEST(mine > 0.0);
    const double imbalance = part.imbalance(c, mine);
    BOOST_TEST(imbalance >= 1.0);
    BOOST_TEST(imbalance < 1.3);
    BOOST_TEST(c.max(imbalance) == c.min(imbalance));
    // The same points, now held by their owners: the same cuts (they depend on the points alone).
    std::vector<std::array<double, Dim>> p;
    std::vector<double> w;
    std::vector<long> id;
    for (std::size_t i = 0; i < grid.points.size(); ++i)
        if (owners[i] == c.rank()) p.push_back(grid.points[i]), w.push_back(1.0), id.push_back(grid.ids[i]);
    Partition<Dim> again;
    again.balance(c, p, w, id);
    BOOST_TEST((boxes_of(again) == boxes_of(part)));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(weights_and_reach, D, Dims) {
    constexpr int Dim = D::value;
    Comm& c = Comm::world();
    const int n = c.size();
    const Lattice<Dim> grid(true);
    const Partition<Dim> part = balanced(c, grid);
    double mine = 0.0;
    for (std::size_t i = 0; i < grid.points.size(); ++i)
        if (part.owner(grid.points[i]) == c.rank()) mine += grid.weights[i];
    BOOST_TEST(part.imbalance(c, mine) < 1.3);
    std::mt19937 rng(12345);  // the same points on every rank
    std::uniform_real_distribution<double> u(-0.2, 1.2);
    bool agrees = true;
    for (int k = 0; k < 2000; ++k) {
        std::array<double, Dim> x;
        for (auto& v : x) v = u(rng);
        for (double reach : {0.0, 0.01, 0.07, 0.3, 5.0}) agrees = agrees && within_agrees(part, n, x, reach);
    }
    for (const auto& x : grid.points) agrees = agrees && within_agrees(part, n, x, 1.0 / 40);
    BOOST_TEST(agrees);
    std::array<double, Dim> x;
    x.fill(0.5);
    std::vector<int> near;
    part.ranks_within(x, 10.0, near);
    BOOST_TEST(near.size() == static_cast<std::size_t>(n));
}

BOOST_AUTO_TEST_CASE_TEMPLATE(thinnest, D, Dims) {
    constexpr int Dim = D::value;
    Comm& c = Comm::world();
    const int n = c.size();
    const Partition<Dim> part = balanced(c, Lattice<Dim>());
    std::array<double, Dim> lo{}, hi;
    hi.fill(1.0);
    double expected = std::numeric_limits<double>::infinity();
    for (int r = 0; r < n; ++r)
        for (int d = 0; d < Dim; ++d)
            expected = std::min(expected, std::min(part.box_hi(r)[d], 1.0) - std::max(part.box_lo(r)[d], 0.0));
    BOOST_TEST(expected > 0.0);  // every box meets the inside of the unit square or cube
    BOOST_TEST(part.thinnest(lo, hi) == expected);
    BOOST_TEST(part.thinnest(lo, hi) > (n == 1 ? 0.99 : n <= 3 ? 0.2 : 0.0));
    BOOST_TEST(part.thinnest(lo, hi) <= 1.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(few_points, D, Dims) {
    constexpr int Dim = D::value;
    Comm& c = Comm::world();
    const int n = c.size();
    // Two points, both on rank 0, for any number of ranks; then no point at all.
    std::vector<std::array<double, Dim>> p;
    std::vector<double> w;
    std::vector<long> id;
    if (c.root())
        for (int k = 0; k < 2; ++k) {
            std::array<double, Dim> x;
            x.fill(0.25 + 0.5 * k);
            p.push_back(x), w.push_back(1.0), id.push_back(k);
        }
    Partition<Dim> part;
    part.balance(c, p, w, id);
    std::vector<std::array<double, Dim>> both;
    for (int k = 0; k < 2; ++k) both.emplace_back().fill(0.25 + 0.5 * k);
    BOOST_TEST(owned_once(part, n, both));
    BOOST_TEST(same_everywhere(c, boxes_of(part)));
    bool agrees = true;
    for (const auto& x : both)
        for (double reach : {0.0, 0.1, 1.0}) agrees = agrees && within_agrees(part, n, x, reach);
    BOOST_TEST(agrees);
    const std::string before = boxes_of(part);
    part.balance(c, {}, {}, {});
    BOOST_TEST((boxes_of(part) == before));
    BOOST_CHECK_THROW(part.balance(c, both, {}, {}), std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()

int main(int argc, char* argv[]) {
    Comm& c = Comm::world();  // starts MPI before any test (and before Boost.Test reads the arguments)
    // RODEM_TEST_ABORT=code: the last rank ends the run with that code while the others wait in
    // a barrier (the abort tests: the run must end, not hang).
    if (const char* code = std::getenv("RODEM_TEST_ABORT")) {
        if (c.rank() == c.size() - 1) c.abort(std::atoi(code));
        c.barrier();
        return 0;
    }
    return boost::unit_test::unit_test_main(init_unit_test, argc, argv);
}
