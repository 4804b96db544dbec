#include "fma_peak.h"

#include <time.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <utility>

namespace omni::bench {

double fma_peak_flops(kernels::Isa isa, int64_t iterations, float* sink) {
  switch (isa) {
#if defined(__x86_64__)
    case kernels::Isa::kAvx2: return detail::fma_loop_avx2(iterations, sink);
    case kernels::Isa::kAvx512: return detail::fma_loop_avx512(iterations, sink);
#endif
#if defined(__aarch64__)
    case kernels::Isa::kNeon: return detail::fma_loop_neon(iterations, sink);
#endif
    default: return 0.0;
  }
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peak_gflops_per_cpu_second(kernels::Isa isa) {
  static std::mutex mutex;
  static std::map<kernels::Isa, double> cache;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(isa); it != cache.end()) return it->second;
  auto thread_cpu_seconds = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  constexpr int64_t kIterations = 2'000'000;
  double best = 0.0;
  float sink = 0.0f;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const double start = thread_cpu_seconds();
    const double flops = fma_peak_flops(isa, kIterations, &sink);
    const double seconds = thread_cpu_seconds() - start;
    if (seconds > 0) best = std::max(best, flops / seconds * 1e-9);
  }
  if (sink == 12345.0f) best += 1e-9;  // keeps the loop's result live
  return cache[isa] = best;
}

}  // namespace omni::bench
