// The normalization rows of simd/norm.h for AVX-512.
#define OMNI_SIMD_BODY
#include "simd/norm.h"

namespace omni::kernels::simd {
extern const NormOps norm_avx512 = make_norm_ops<Avx512>();
}  // namespace omni::kernels::simd
