// SPDX-License-Identifier: MIT
// Domain<Dim>::Census: what the grown skins' rule needs from every process (SkinCensus), so that a
// distributed run gives each body the half skin a single process gives it. Then its lists are
// rebuilt at the serial run's steps, and a periodic box wraps its bodies at the same steps.
// Included by domain_impl.hpp only.
#pragma once
#include <bit>
#include <cstdint>

namespace rodem {

template <int Dim>
class Domain<Dim>::Census final : public SkinCensus {
  public:
    explicit Census(Domain& d) : d_(d) {}

    void add_counts(std::vector<int>& per_body) override {
        // Backwards along the refresh's routes, as return_forces: a ghost's count to its owner,
        // in the order the owner sent it. The routes hold every ghost the lists pair with.
        auto& comm = d_.comm_;
        auto& out = d_.routes_to(d_.ghost_sources_);
        for (int r : d_.ghost_sources_)
            for (int b : d_.ghost_from_[r]) detail::put_raw(out[r], per_body[b]), per_body[b] = 0;
        comm.exchange_with(d_.ghost_sources_, out, d_.ghost_sinks_, d_.route_in_);
        for (int source : d_.ghost_sinks_) {
            const std::string& bytes = d_.route_in_[source];
            const auto& owned = d_.ghost_to_[source];
            if (bytes.size() != owned.size() * sizeof(int))
                throw std::logic_error(fmt::format("process {}: {} bytes of counts from process {}, expected {} bodies",
                                                   comm.rank(), bytes.size(), source, owned.size()));
            std::size_t pos = 0;
            for (int b : owned) per_body[b] += detail::get_raw<int>(bytes, pos);
        }
    }
    double max(double value) override { return d_.comm_.max(value); }
    long sum(long value) override { return d_.comm_.sum(value); }

    double select(const std::vector<double>& values, long k) override {
        // Radix selection on the bits, a byte at a time from the top: a finite non-negative
        // double orders as its bits do. Eight histograms over the processes, whatever their number.
        std::uint64_t prefix = 0, known = 0;  // (the bits fixed so far, and which)
        std::vector<long> count(256);
        for (int shift = 56; shift >= 0; shift -= 8) {
            std::fill(count.begin(), count.end(), 0L);
            for (double v : values) {
                const auto bits = std::bit_cast<std::uint64_t>(v + 0.0);  // (+0 for -0)
                if ((bits & known) == prefix) ++count[(bits >> shift) & 255];
            }
            d_.comm_.sum(count.data(), 256);
            std::uint64_t digit = 0;
            while (digit < 255 && k >= count[digit]) k -= count[digit++];
            prefix |= digit << shift;
            known |= std::uint64_t{255} << shift;
        }
        return std::bit_cast<double>(prefix);
    }

  private:
    Domain& d_;
};

}  // namespace rodem
