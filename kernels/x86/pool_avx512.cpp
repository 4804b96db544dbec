// The pooling plane functions of simd/pool.h for AVX-512.
#define OMNI_SIMD_BODY
#include "simd/pool.h"

namespace omni::kernels::simd {
extern const PoolOps pool_avx512 = make_pool_ops<Avx512>();
}  // namespace omni::kernels::simd
