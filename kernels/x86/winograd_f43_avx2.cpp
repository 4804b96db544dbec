// Winograd F(4x4, 3x3) input and output transforms for AVX2 + FMA: 8 tiles per YMM vector
// (the templates of gemm/winograd_transform.h under this file's ISA flags).
#include <immintrin.h>

#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
namespace {

struct Avx2 {
  static constexpr int kLanes = 8;
  using Vec = winograd_detail::Lanes<kLanes>::Vec;
  static __m256i lanes(int lo, int hi) {
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    return _mm256_and_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(hi), lane),
                            _mm256_cmpgt_epi32(lane, _mm256_set1_epi32(lo - 1)));
  }
  static Vec load_range(const float* p, int lo, int hi) { return (Vec)_mm256_maskload_ps(p, lanes(lo, hi)); }
  static void store_first(float* p, Vec v, int n) { _mm256_maskstore_ps(p, lanes(0, n), (__m256)v); }
};

}  // namespace

extern const WinogradF43Transforms winograd_f43_avx2{.isa = Isa::kAvx2,
                                                     .lanes = Avx2::kLanes,
                                                     .input = winograd_detail::input_segment<Avx2>,
                                                     .output = winograd_detail::output_segment<Avx2>};

}  // namespace omni::kernels::gemm
