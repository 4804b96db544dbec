// The pooling plane functions of simd/pool.h for AVX2 + FMA3.
#define OMNI_SIMD_BODY
#include "simd/pool.h"

namespace omni::kernels::simd {
extern const PoolOps pool_avx2 = make_pool_ops<Avx2>();
}  // namespace omni::kernels::simd
