// SGEMM micro-kernel for AVX2 + FMA3: a 6 x 16 tile is 12 YMM accumulators, plus two B
// vectors and one broadcast of A: 15 of the 16 registers.
#include <immintrin.h>

#include "gemm/sgemm_tile.h"

namespace omni::kernels::gemm {
namespace {

struct Avx2 {
  using Vec = __m256;
  static constexpr int kLanes = 8;
  static constexpr bool kLaneFma = false;
  static Vec zero() { return _mm256_setzero_ps(); }
  static Vec load(const float* p) { return _mm256_load_ps(p); }
  static Vec loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void storeu(float* p, Vec v) { _mm256_storeu_ps(p, v); }
  static __m256i lane_mask(size_t n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static Vec load_partial(const float* p, size_t n) { return _mm256_maskload_ps(p, lane_mask(n)); }
  static void store_partial(float* p, Vec v, size_t n) { _mm256_maskstore_ps(p, lane_mask(n), v); }
  static Vec broadcast(const float* p) { return _mm256_broadcast_ss(p); }
  static Vec fma(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
  static Vec add(Vec a, Vec b) { return _mm256_add_ps(a, b); }
  static Vec mul(Vec a, Vec b) { return _mm256_mul_ps(a, b); }
  static Vec max(Vec a, Vec b) { return _mm256_max_ps(a, b); }
};

void run_6x16(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
              const SgemmTileArgs& args) {
  detail::sgemm_tile<Avx2, 6, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 256 x 16 panel of B is 16 KiB, half of L1.
extern const SgemmMicroKernelInfo sgemm_6x16_avx2{
    .name = "sgemm_6x16_avx2", .isa = Isa::kAvx2, .mr = 6, .nr = 16, .kc = 256, .mc = 96, .nc = 192, .run = run_6x16};

}  // namespace omni::kernels::gemm
