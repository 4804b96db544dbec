#include <arm_neon.h>

#include "fma_peak.h"

namespace omni::bench::detail {

// 16 chains of 4 lanes: covers 2 to 4 FMA pipes of latency 4.
double fma_loop_neon(int64_t iterations, float* sink) {
  constexpr int kChains = 16;
  float32x4_t acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = vdupq_n_f32(static_cast<float>(i) * 1e-3f);
  const float32x4_t x = vdupq_n_f32(0.999f), y = vdupq_n_f32(1e-4f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < kChains; ++i) acc[i] = vfmaq_f32(y, acc[i], x);
  }
  float32x4_t sum = acc[0];
  for (int i = 1; i < kChains; ++i) sum = vaddq_f32(sum, acc[i]);
  *sink = vaddvq_f32(sum);
  return 2.0 * 4 * kChains * static_cast<double>(iterations);
}

}  // namespace omni::bench::detail
