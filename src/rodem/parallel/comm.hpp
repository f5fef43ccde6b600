// SPDX-License-Identifier: MIT
// The processes of a distributed run and what they say to each other. One Comm per process
// (Comm::world()); the MPI build (RODEM_MPI) talks through MPI, the default build is one process
// and every operation is local. This header names no MPI type, so that the rest of the code
// compiles the same way in both builds.
//
// Every operation except rank(), size(), root(), the traffic counters and abort() is collective:
// every rank calls it, in the same order. Reductions give the same bits on every rank and do not
// depend on the order in which ranks are combined (integer sums, max/min with NaN winning), so
// that a result never depends on the number of ranks or on the network.
//
// MPI starts on the first call of world(): MPI_Init_thread with MPI_THREAD_FUNNELED (only the
// thread that started MPI communicates; OpenMP teams compute between the calls), unless
// something else (a Python host, say) started it already. MPI_Finalize runs at exit (std::atexit),
// and only when world() started MPI. A program built with MPI and started without mpirun runs
// as a single rank. An error on one rank must end the run through abort(): a rank that throws
// or exits alone leaves the others waiting in their next collective.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace rodem::parallel {

// -Wpedantic knows no 128-bit integer; the fixed-point force sums need one.
__extension__ typedef __int128 int128;

class Comm {
  public:
    /// The one communicator of this process: all ranks of the run (MPI starts on the first call).
    static Comm& world();
    /// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun: what they put
    /// in its environment), read without starting MPI; always false in the serial build. A
    /// program started otherwise need not start MPI at all (world() would, as one rank, at the
    /// cost of MPI's start-up and, with Open MPI, its shared-memory files).
    static bool launched();
    Comm(const Comm&) = delete;
    Comm& operator=(const Comm&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    bool root() const { return rank_ == 0; }

    /// Reductions over all ranks. max/min: NaN if any rank's value is NaN, +0 above -0.
    double max(double value);
    /// Element-wise max in place (as max), in one reduction; every rank passes the same n.
    void max(double* values, int n);
    double min(double value);
    long sum(long value);
    bool any(bool value);
    /// Element-wise sums in place; every rank passes the same n.
    void sum(long* values, int n);
    /// Exact (modulo 2^128, so exact whenever the true sum fits) and independent of order.
    void sum(int128* values, int n);
    /// The largest value, ties broken by the smallest key: (value, key). NaN counts as largest.
    std::pair<double, long> max_loc(double value, long key);

    /// Rank `from`'s bytes, on every rank.
    void broadcast(std::string& bytes, int from = 0);
    /// Every rank's bytes in rank order on rank `to`; an empty vector on the others.
    std::vector<std::string> gather(const std::string& bytes, int to = 0);
    /// Every rank's bytes in rank order, on every rank.
    std::vector<std::string> all_gather(const std::string& bytes);

    /// (rank, bytes): a destination on the way out, a source on the way in.
    using Message = std::pair<int, std::string>;
    /// Sparse exchange: sends each (destination, bytes), to itself too; returns what this rank
    /// received, ordered by source rank, then in the order the source listed them. No rank needs
    /// to know who sends to it. A destination outside [0, size()) throws std::out_of_range before
    /// anything is sent (on that rank only: a program error).
    std::vector<Message> exchange(const std::vector<Message>& out);
    /// Between known neighbours (e.g. ghosts' motion along routes both sides know): out[r] goes
    /// to each rank r of `sinks`, and in[r] receives the one message of each rank r of `sources`
    /// (both ascending; itself may be among them; out and in have size() entries, the others left
    /// as they are). No count exchange, so its cost does not grow with size(); the caller keeps
    /// the buffers from call to call, so that an exchange every step allocates nothing once they
    /// have grown.
    void exchange_with(const std::vector<int>& sinks, const std::vector<std::string>& out,
                       const std::vector<int>& sources, std::vector<std::string>& in);

    void barrier();
    /// Ends every rank of the run with exit_code (MPI_Abort; std::exit in the serial build).
    [[noreturn]] void abort(int exit_code);

    /// Traffic this rank sent since the last reset_traffic(), counted as point-to-point messages:
    /// exchange, one message per destination rank other than itself (the bytes of all its pairs,
    /// with their lengths); gather, one message to the root from each other rank; all_gather,
    /// its bytes to each other rank; broadcast, the root's bytes to each other rank. The
    /// reductions and the sizes that precede each transfer (a few numbers) are not counted.
    long bytes_sent() const { return bytes_sent_; }
    long messages_sent() const { return messages_sent_; }
    void reset_traffic() { bytes_sent_ = messages_sent_ = 0; }

    /// The build's distributed features, for --version: "MPI", or "" in the serial build.
    static const char* features();

  private:
    Comm();
    void count(long messages, long bytes) { messages_sent_ += messages, bytes_sent_ += messages * bytes; }

    int rank_ = 0, size_ = 1;
    long bytes_sent_ = 0, messages_sent_ = 0;
};

}  // namespace rodem::parallel
