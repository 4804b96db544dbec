// Winograd F(4x4, 3x3) input and output transforms for AVX-512: 16 tiles per ZMM vector
// (the templates of gemm/winograd_transform.h under this file's ISA flags).
#include <immintrin.h>

#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
namespace {

struct Avx512 {
  static constexpr int kLanes = 16;
  using Vec = winograd_detail::Lanes<kLanes>::Vec;
  static __mmask16 lanes(int lo, int hi) { return static_cast<__mmask16>(((1u << hi) - 1) & ~((1u << lo) - 1)); }
  static Vec load_range(const float* p, int lo, int hi) { return (Vec)_mm512_maskz_loadu_ps(lanes(lo, hi), p); }
  static void store_first(float* p, Vec v, int n) { _mm512_mask_storeu_ps(p, lanes(0, n), (__m512)v); }
};

}  // namespace

extern const WinogradF43Transforms winograd_f43_avx512{.isa = Isa::kAvx512,
                                                       .lanes = Avx512::kLanes,
                                                       .input = winograd_detail::input_segment<Avx512>,
                                                       .output = winograd_detail::output_segment<Avx512>};

}  // namespace omni::kernels::gemm
