// What kernels_bench.cpp and its Eigen peer (eigen_sgemm_peer.cpp) share: the GEMM shapes
// and the GFLOP/s and peak-fraction counters.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "omni/kernels/cpu_features.h"

namespace omni::bench {

struct GemmShape {
  const char* name;
  int64_t m, n, k;
};

// GFLOPs and peak_frac (see kernels_bench.cpp) of `flops_per_iteration` on `isa`.
void set_counters(benchmark::State& state, double flops_per_iteration, kernels::Isa isa, double cpu_seconds);

// Registers Sgemm/eigen_<isa>/<shape>/threads:T for every shape.
void register_eigen_sgemm(const std::vector<GemmShape>& shapes, int threads);

}  // namespace omni::bench
