// Winograd F(4x4, 3x3) input and output transforms for aarch64 NEON: 4 tiles per Q vector
// (the templates of gemm/winograd_transform.h; the shuffles become uzp / zip / ext).
#define OMNI_SIMD_BODY
#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
extern const WinogradF43Transforms winograd_f43_neon = make_winograd_f43_transforms<simd::Neon>(Isa::kNeon);
}  // namespace omni::kernels::gemm
