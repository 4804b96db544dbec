// Winograd F(4x4, 3x3) input and output transforms for AVX2 + FMA: 8 tiles per YMM vector
// (the templates of gemm/winograd_transform.h under this file's ISA flags).
#define OMNI_SIMD_BODY
#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
extern const WinogradF43Transforms winograd_f43_avx2 = make_winograd_f43_transforms<simd::Avx2>(Isa::kAvx2);
}  // namespace omni::kernels::gemm
