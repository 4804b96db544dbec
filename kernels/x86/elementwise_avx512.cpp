// The elementwise rows of simd/elementwise.h for AVX-512.
#define OMNI_SIMD_BODY
#include "simd/elementwise.h"

namespace omni::kernels::simd {
extern const ElementwiseOps elementwise_avx512 = make_elementwise_ops<Avx512>();
}  // namespace omni::kernels::simd
