// SPDX-License-Identifier: MIT
// The MPI Comm. It talks on its own duplicate of MPI_COMM_WORLD, so that its messages never
// match a library's (Zoltan duplicates its own too). The exact reductions are user operations
// on byte-block datatypes (one process image on every rank: no conversion between ranks).
#include <mpi.h>

#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "rodem/parallel/comm.hpp"

namespace rodem::parallel {
namespace {

struct KeyedValue {
    double value;
    long key;
};

/// What lives between MPI_Init and MPI_Finalize (trivially destructible: finish() frees it).
struct Mpi {
    MPI_Comm comm = MPI_COMM_NULL;
    MPI_Datatype int128_type = MPI_DATATYPE_NULL, keyed_type = MPI_DATATYPE_NULL;
    MPI_Op max_op = MPI_OP_NULL, min_op = MPI_OP_NULL, sum128_op = MPI_OP_NULL, max_loc_op = MPI_OP_NULL;
    bool started_mpi = false;
};
Mpi mpi;

/// NaN wins (so that any rank's NaN is seen), and +0 is above -0: a total order, hence the
/// same answer in any combination order.
double larger(double a, double b) {
    if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<double>::quiet_NaN();
    if (a == b) return std::signbit(a) ? b : a;
    return a > b ? a : b;
}
double smaller(double a, double b) {
    if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<double>::quiet_NaN();
    if (a == b) return std::signbit(a) ? a : b;
    return a < b ? a : b;
}

void max_fn(void* in, void* inout, int* n, MPI_Datatype*) {
    const auto* a = static_cast<const double*>(in);
    auto* b = static_cast<double*>(inout);
    for (int i = 0; i < *n; ++i) b[i] = larger(a[i], b[i]);
}
void min_fn(void* in, void* inout, int* n, MPI_Datatype*) {
    const auto* a = static_cast<const double*>(in);
    auto* b = static_cast<double*>(inout);
    for (int i = 0; i < *n; ++i) b[i] = smaller(a[i], b[i]);
}
/// Unsigned addition wraps modulo 2^128: associative and commutative, so exact in any order.
void sum128_fn(void* in, void* inout, int* n, MPI_Datatype*) {
    __extension__ typedef unsigned __int128 uint128;
    for (int i = 0; i < *n; ++i) {
        uint128 a, b;
        std::memcpy(&a, static_cast<const char*>(in) + 16 * i, 16);
        std::memcpy(&b, static_cast<char*>(inout) + 16 * i, 16);
        b += a;
        std::memcpy(static_cast<char*>(inout) + 16 * i, &b, 16);
    }
}
void max_loc_fn(void* in, void* inout, int* n, MPI_Datatype*) {
    const auto* a = static_cast<const KeyedValue*>(in);
    auto* b = static_cast<KeyedValue*>(inout);
    for (int i = 0; i < *n; ++i) {
        const bool an = std::isnan(a[i].value), bn = std::isnan(b[i].value);
        bool a_wins = a[i].key < b[i].key;  // equal values (two NaNs, or -0 and +0 too)
        if (an != bn)
            a_wins = an;
        else if (!an && a[i].value != b[i].value)
            a_wins = a[i].value > b[i].value;
        if (a_wins) b[i] = a[i];
    }
}

void finish() {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (finalized) return;
    for (MPI_Op* op : {&mpi.max_op, &mpi.min_op, &mpi.sum128_op, &mpi.max_loc_op})
        if (*op != MPI_OP_NULL) MPI_Op_free(op);
    for (MPI_Datatype* t : {&mpi.int128_type, &mpi.keyed_type})
        if (*t != MPI_DATATYPE_NULL) MPI_Type_free(t);
    if (mpi.comm != MPI_COMM_NULL) MPI_Comm_free(&mpi.comm);
    if (mpi.started_mpi) MPI_Finalize();
}

[[noreturn]] void fail(const std::string& why) {
    std::fprintf(stderr, "rodem: %s\n", why.c_str());
    std::fflush(nullptr);
    MPI_Abort(mpi.comm != MPI_COMM_NULL ? mpi.comm : MPI_COMM_WORLD, 70);
    std::_Exit(70);
}

/// MPI counts are int: a transfer of 2 GiB or more ends the run rather than being cut short.
int count_of(long long n, const char* what) {
    if (n > INT_MAX) fail(std::string("Comm::") + what + ": over 2 GiB in one transfer");
    return static_cast<int>(n);
}

void check_rank(int r, int size, const char* what) {
    if (r < 0 || r >= size)
        throw std::out_of_range(std::string("Comm::") + what + ": rank " + std::to_string(r) + " of " +
                                std::to_string(size));
}

/// Displacements of blocks of the given sizes, and their total.
long long offsets(const std::vector<long long>& sizes, std::vector<int>& counts, std::vector<int>& displs,
                  const char* what) {
    counts.resize(sizes.size());
    displs.resize(sizes.size());
    long long total = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) {
        counts[i] = count_of(sizes[i], what);
        displs[i] = count_of(total, what);
        total += sizes[i];
    }
    count_of(total, what);
    return total;
}

std::vector<std::string> split(const std::string& all, const std::vector<int>& counts, const std::vector<int>& displs) {
    std::vector<std::string> parts(counts.size());
    for (std::size_t i = 0; i < counts.size(); ++i) parts[i] = all.substr(displs[i], counts[i]);
    return parts;
}

}  // namespace

Comm::Comm() {
    int started = 0;
    MPI_Initialized(&started);
    if (!started) {
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
        mpi.started_mpi = true;
        if (provided < MPI_THREAD_FUNNELED) fail("MPI gives no MPI_THREAD_FUNNELED");
    }
    MPI_Comm_dup(MPI_COMM_WORLD, &mpi.comm);
    MPI_Comm_rank(mpi.comm, &rank_);
    MPI_Comm_size(mpi.comm, &size_);
    static_assert(sizeof(int128) == 16 && sizeof(KeyedValue) == 16);
    MPI_Type_contiguous(16, MPI_BYTE, &mpi.int128_type);
    MPI_Type_commit(&mpi.int128_type);
    MPI_Type_contiguous(16, MPI_BYTE, &mpi.keyed_type);
    MPI_Type_commit(&mpi.keyed_type);
    MPI_Op_create(max_fn, 1, &mpi.max_op);
    MPI_Op_create(min_fn, 1, &mpi.min_op);
    MPI_Op_create(sum128_fn, 1, &mpi.sum128_op);
    MPI_Op_create(max_loc_fn, 1, &mpi.max_loc_op);
    std::atexit(finish);
}

bool Comm::launched() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
        if (std::getenv(v)) return true;
    return false;
}

Comm& Comm::world() {
    static Comm comm;
    return comm;
}

double Comm::max(double value) {
    MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_DOUBLE, mpi.max_op, mpi.comm);
    return value;
}

void Comm::max(double* values, int n) {
    if (n > 0) MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, mpi.max_op, mpi.comm);
}

double Comm::min(double value) {
    MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_DOUBLE, mpi.min_op, mpi.comm);
    return value;
}

long Comm::sum(long value) {
    MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_LONG, MPI_SUM, mpi.comm);
    return value;
}

bool Comm::any(bool value) {
    int v = value ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_LOR, mpi.comm);
    return v != 0;
}

void Comm::sum(long* values, int n) {
    if (n > 0) MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_LONG, MPI_SUM, mpi.comm);
}

void Comm::sum(int128* values, int n) {
    if (n > 0) MPI_Allreduce(MPI_IN_PLACE, values, n, mpi.int128_type, mpi.sum128_op, mpi.comm);
}

std::pair<double, long> Comm::max_loc(double value, long key) {
    KeyedValue v{value, key};
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, mpi.keyed_type, mpi.max_loc_op, mpi.comm);
    return {v.value, v.key};
}

void Comm::broadcast(std::string& bytes, int from) {
    check_rank(from, size_, "broadcast");
    long long n = static_cast<long long>(bytes.size());
    MPI_Bcast(&n, 1, MPI_LONG_LONG, from, mpi.comm);
    if (rank_ != from) bytes.resize(static_cast<std::size_t>(n));
    MPI_Bcast(bytes.data(), count_of(n, "broadcast"), MPI_BYTE, from, mpi.comm);
    if (rank_ == from) count(size_ - 1, static_cast<long>(n));
}

std::vector<std::string> Comm::gather(const std::string& bytes, int to) {
    check_rank(to, size_, "gather");
    long long n = static_cast<long long>(bytes.size());
    std::vector<long long> sizes(rank_ == to ? size_ : 0);
    MPI_Gather(&n, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, to, mpi.comm);
    std::vector<int> counts, displs;
    std::string all;
    if (rank_ == to) all.resize(static_cast<std::size_t>(offsets(sizes, counts, displs, "gather")));
    MPI_Gatherv(bytes.data(), count_of(n, "gather"), MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                to, mpi.comm);
    if (rank_ != to) {
        count(1, static_cast<long>(n));
        return {};
    }
    return split(all, counts, displs);
}

std::vector<std::string> Comm::all_gather(const std::string& bytes) {
    long long n = static_cast<long long>(bytes.size());
    std::vector<long long> sizes(size_);
    MPI_Allgather(&n, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, mpi.comm);
    std::vector<int> counts, displs;
    std::string all(static_cast<std::size_t>(offsets(sizes, counts, displs, "all_gather")), '\0');
    MPI_Allgatherv(bytes.data(), counts[rank_], MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                   mpi.comm);
    count(size_ - 1, static_cast<long>(n));
    return split(all, counts, displs);
}

namespace {

/// All the messages for one rank in one block: their count, their lengths, then their bytes.
void pack(std::string& block, const std::vector<const std::string*>& messages) {
    const std::uint64_t n = messages.size();
    block.append(reinterpret_cast<const char*>(&n), sizeof n);
    for (const std::string* m : messages) {
        const std::uint64_t len = m->size();
        block.append(reinterpret_cast<const char*>(&len), sizeof len);
    }
    for (const std::string* m : messages) block += *m;
}

void unpack(int source, const std::string& block, std::vector<Comm::Message>& in) {
    std::uint64_t n = 0;
    std::memcpy(&n, block.data(), sizeof n);
    std::size_t at = sizeof n * (n + 1);
    for (std::uint64_t i = 0; i < n; ++i) {
        std::uint64_t len = 0;
        std::memcpy(&len, block.data() + sizeof n * (i + 1), sizeof len);
        in.emplace_back(source, block.substr(at, len));
        at += len;
    }
}

/// An exchange's messages by destination (a bad rank throws before anything is sent).
std::vector<std::vector<const std::string*>> by_destination(const std::vector<Comm::Message>& out, int size,
                                                            const char* what) {
    std::vector<std::vector<const std::string*>> by_rank(size);
    for (const auto& m : out) {
        check_rank(m.first, size, what);
        by_rank[m.first].push_back(&m.second);
    }
    return by_rank;
}

/// The end of an exchange: every transfer done, then what came (its own block too) by source.
std::vector<Comm::Message> arrived(std::vector<MPI_Request>& requests, std::vector<std::string>& received,
                                   std::string& own, int rank) {
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    received[rank] = std::move(own);
    std::vector<Comm::Message> in;
    for (int r = 0; r < static_cast<int>(received.size()); ++r)
        if (!received[r].empty()) unpack(r, received[r], in);
    return in;
}

}  // namespace

std::vector<Comm::Message> Comm::exchange(const std::vector<Message>& out) {
    const auto by_rank = by_destination(out, size_, "exchange");
    std::vector<std::string> blocks(size_);
    std::vector<long long> send_sizes(size_, 0), recv_sizes(size_, 0);
    for (int r = 0; r < size_; ++r) {
        if (by_rank[r].empty()) continue;
        pack(blocks[r], by_rank[r]);
        if (r != rank_) send_sizes[r] = static_cast<long long>(blocks[r].size());
    }
    MPI_Alltoall(send_sizes.data(), 1, MPI_LONG_LONG, recv_sizes.data(), 1, MPI_LONG_LONG, mpi.comm);
    // One exchange's messages cannot meet the next one's: a rank sends again only after the
    // next Alltoall, which every receiver joins after its Waitall (and MPI keeps pair order).
    constexpr int tag = 1;
    std::vector<std::string> received(size_);
    std::vector<MPI_Request> requests;
    requests.reserve(2 * static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r) {
        if (recv_sizes[r] == 0) continue;
        received[r].resize(static_cast<std::size_t>(recv_sizes[r]));
        requests.emplace_back();
        MPI_Irecv(received[r].data(), count_of(recv_sizes[r], "exchange"), MPI_BYTE, r, tag, mpi.comm,
                  &requests.back());
    }
    for (int r = 0; r < size_; ++r) {
        if (send_sizes[r] == 0) continue;
        requests.emplace_back();
        MPI_Isend(blocks[r].data(), count_of(send_sizes[r], "exchange"), MPI_BYTE, r, tag, mpi.comm,
                  &requests.back());
        count(1, static_cast<long>(send_sizes[r]));
    }
    return arrived(requests, received, blocks[rank_], rank_);
}

void Comm::exchange_with(const std::vector<int>& sinks, const std::vector<std::string>& out,
                         const std::vector<int>& sources, std::vector<std::string>& in) {
    for (int r : sinks) check_rank(r, size_, "exchange_with");
    for (int r : sources) check_rank(r, size_, "exchange_with");
    // Its own tag: its messages never meet exchange()'s, and MPI keeps each pair's order, so one
    // call's message from a source is the first one waiting from it.
    constexpr int tag = 2;
    static std::vector<MPI_Request> requests;  // (kept: no allocation per call)
    requests.clear();
    for (int r : sinks) {
        if (r == rank_) continue;
        requests.emplace_back();
        MPI_Isend(out[r].data(), count_of(static_cast<long long>(out[r].size()), "exchange_with"), MPI_BYTE, r, tag,
                  mpi.comm, &requests.back());
        count(1, static_cast<long>(out[r].size()));
    }
    for (int r : sources) {
        if (r == rank_) {
            in[r] = out[r];
            continue;
        }
        MPI_Status status;
        MPI_Probe(r, tag, mpi.comm, &status);
        int bytes = 0;
        MPI_Get_count(&status, MPI_BYTE, &bytes);
        in[r].resize(static_cast<std::size_t>(bytes));
        MPI_Recv(in[r].data(), bytes, MPI_BYTE, r, tag, mpi.comm, MPI_STATUS_IGNORE);
    }
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
}

void Comm::barrier() { MPI_Barrier(mpi.comm); }

void Comm::abort(int exit_code) {
    std::fflush(nullptr);
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Abort(mpi.comm, exit_code);
    std::_Exit(exit_code);
}

const char* Comm::features() { return "MPI"; }

}  // namespace rodem::parallel
