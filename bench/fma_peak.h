// Register-resident FMA loops, one per ISA (bench/fma_peak_<isa>.cpp, each compiled with its
// ISA's flags): independent accumulator chains, enough to cover FMA latency times the FMA
// ports, so the loop runs at the core's FMA throughput. They give the machine's measured peak,
// the denominator of every "fraction of peak" counter.
#pragma once

#include <cstdint>

#include "omni/kernels/cpu_features.h"

namespace omni::bench {

// Runs `iterations` of the loop of `isa` and returns the floating-point operations done
// (2 per FMA lane), or 0 when this build has no loop for it. The result `sink` keeps the
// work observable.
double fma_peak_flops(kernels::Isa isa, int64_t iterations, float* sink);

// Measured peak of one core for `isa`, in GFLOP per second of CPU time (the loop on one
// thread, timed by that thread's CPU clock, best of a few): on a shared machine, CPU time
// does not count the slices other processes take. Measured once per process.
double peak_gflops_per_cpu_second(kernels::Isa isa);

// The CPU time of the whole process (all threads), in seconds.
double process_cpu_seconds();

namespace detail {
double fma_loop_avx2(int64_t iterations, float* sink);
double fma_loop_avx512(int64_t iterations, float* sink);
double fma_loop_neon(int64_t iterations, float* sink);
}  // namespace detail

}  // namespace omni::bench
