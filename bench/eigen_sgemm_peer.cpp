// The peer of our SGEMM at the same shapes (kernels_bench.cpp's kGemmShapes): Eigen's
// general matrix product, C = A * B on row-major float matrices, with Eigen's own OpenMP
// threads. This file alone is built with the build machine's ISA flags (-march=native), so
// Eigen vectorizes as a user compiling it for this CPU would; its benchmarks are registered
// only where that ISA is available at run time. Names: Sgemm/eigen_<isa>/<shape>/threads:T.
#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include <string>

#include "eigen_sgemm_peer.h"
#include "fma_peak.h"
#include "omni/kernels/cpu_features.h"

namespace omni::bench {
namespace {

#if defined(__AVX512F__)
constexpr kernels::Isa kEigenIsa = kernels::Isa::kAvx512;
#elif defined(__AVX2__) && defined(__FMA__)
constexpr kernels::Isa kEigenIsa = kernels::Isa::kAvx2;
#elif defined(__aarch64__)
constexpr kernels::Isa kEigenIsa = kernels::Isa::kNeon;
#else
constexpr kernels::Isa kEigenIsa = kernels::Isa::kReference;
#endif

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void eigen_gemm(benchmark::State& state, GemmShape shape, int threads) {
  Eigen::setNbThreads(threads);
  const RowMajor a = RowMajor::Constant(shape.m, shape.k, 0.5f), b = RowMajor::Constant(shape.k, shape.n, 0.25f);
  RowMajor c(shape.m, shape.n);
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, 2.0 * shape.m * shape.n * shape.k, kEigenIsa, process_cpu_seconds() - cpu_start);
  Eigen::setNbThreads(0);
}

}  // namespace

void register_eigen_sgemm(const std::vector<GemmShape>& shapes, int threads) {
  if (kEigenIsa == kernels::Isa::kReference || !kernels::isa_available(kEigenIsa)) return;
  const std::string t = "/threads:" + std::to_string(threads);
  for (const GemmShape& s : shapes) {
    benchmark::RegisterBenchmark(("Sgemm/eigen_" + std::string(kernels::isa_name(kEigenIsa)) + "/" + s.name + t).c_str(),
                                 eigen_gemm, s, threads)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace omni::bench
