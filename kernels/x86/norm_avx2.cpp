// The normalization rows of simd/norm.h for AVX2 + FMA3.
#define OMNI_SIMD_BODY
#include "simd/norm.h"

namespace omni::kernels::simd {
extern const NormOps norm_avx2 = make_norm_ops<Avx2>();
}  // namespace omni::kernels::simd
