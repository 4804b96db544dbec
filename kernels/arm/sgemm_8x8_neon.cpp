// SGEMM micro-kernel for aarch64 NEON: an 8 x 8 tile is 16 Q accumulators; each k loads two
// vectors of A and two of B and multiplies by A's lanes (fmla by element): 20 of 32 registers.
#include <arm_neon.h>

#include "gemm/sgemm_tile.h"

namespace omni::kernels::gemm {
namespace {

struct Neon {
  using Vec = float32x4_t;
  static constexpr int kLanes = 4;
  static constexpr bool kLaneFma = true;
  static Vec zero() { return vdupq_n_f32(0.0f); }
  static Vec load(const float* p) { return vld1q_f32(p); }
  static Vec loadu(const float* p) { return vld1q_f32(p); }
  static void storeu(float* p, Vec v) { vst1q_f32(p, v); }
  // No lane masks on NEON: partial vectors go through a stack copy (tails only).
  static Vec load_partial(const float* p, size_t n) {
    float lanes[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (size_t i = 0; i < n; ++i) lanes[i] = p[i];
    return vld1q_f32(lanes);
  }
  static void store_partial(float* p, Vec v, size_t n) {
    float lanes[4];
    vst1q_f32(lanes, v);
    for (size_t i = 0; i < n; ++i) p[i] = lanes[i];
  }
  static Vec broadcast(const float* p) { return vld1q_dup_f32(p); }
  static Vec fma(Vec a, Vec b, Vec c) { return vfmaq_f32(c, a, b); }
  template <int Lane> static Vec fma_lane(Vec c, Vec b, Vec a) { return vfmaq_laneq_f32(c, b, a, Lane); }
  static Vec add(Vec a, Vec b) { return vaddq_f32(a, b); }
  static Vec mul(Vec a, Vec b) { return vmulq_f32(a, b); }
  static Vec max(Vec a, Vec b) { return vmaxq_f32(a, b); }
};

void run_8x8(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
             const SgemmTileArgs& args) {
  detail::sgemm_tile<Neon, 8, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 256 x 8 panel of B is 8 KiB, a quarter of a 32 KiB L1 (Cortex-A78: 64 KiB).
extern const SgemmMicroKernelInfo sgemm_8x8_neon{
    .name = "sgemm_8x8_neon", .isa = Isa::kNeon, .mr = 8, .nr = 8, .kc = 256, .mc = 128, .nc = 128, .run = run_8x8};

}  // namespace omni::kernels::gemm
