// The elementwise rows of simd/elementwise.h for AVX2 + FMA3.
#define OMNI_SIMD_BODY
#include "simd/elementwise.h"

namespace omni::kernels::simd {
extern const ElementwiseOps elementwise_avx2 = make_elementwise_ops<Avx2>();
}  // namespace omni::kernels::simd
