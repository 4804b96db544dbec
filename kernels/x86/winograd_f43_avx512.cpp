// Winograd F(4x4, 3x3) input and output transforms for AVX-512: 16 tiles per ZMM vector
// (the templates of gemm/winograd_transform.h under this file's ISA flags).
#define OMNI_SIMD_BODY
#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
extern const WinogradF43Transforms winograd_f43_avx512 = make_winograd_f43_transforms<simd::Avx512>(Isa::kAvx512);
}  // namespace omni::kernels::gemm
