// SPDX-License-Identifier: MIT
// wait_cost: the CPU a waiting OpenMP thread spends per wait, under the wait policy of the
// environment (OMP_WAIT_POLICY, GOMP_SPINCOUNT). A team of two starts `waits` times and meets
// at a barrier while the first thread sleeps `sleep_us` before it; the process's CPU time per
// wait is then the second thread's spinning, or its sleep and wake-up (docs/design.md):
//   for s in 0 1000 3000 10000 30000; do GOMP_SPINCOUNT=$s build/bench/bench_wait_cost; done
#include <omp.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <thread>

#include <fmt/format.h>

#include "common.hpp"

int main(int argc, char** argv) {
    const rodem::bench::Args args(argc, argv);
    const long waits = args.integer("waits", 100);
    const long sleep_us = args.integer("sleep_us", 20000);
    auto cpu_s = [] {
        timespec t{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
        return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
    };
    const double c0 = cpu_s();
    for (long k = 0; k < waits; ++k) {
#pragma omp parallel num_threads(2)
        {
            if (omp_get_thread_num() == 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us));
#pragma omp barrier
        }
    }
    const double per_wait_us = (cpu_s() - c0) / static_cast<double>(waits) * 1e6;
    const char* spin = std::getenv("GOMP_SPINCOUNT");
    const char* policy = std::getenv("OMP_WAIT_POLICY");
    fmt::print("RESULT GOMP_SPINCOUNT={} OMP_WAIT_POLICY={} waits={} sleep_us={} cpu_per_wait_us={:.1f}\n",
               spin ? spin : "unset", policy ? policy : "unset", waits, sleep_us, per_wait_us);
    return 0;
}
