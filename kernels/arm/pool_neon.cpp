// The pooling plane functions of simd/pool.h for aarch64 NEON.
#define OMNI_SIMD_BODY
#include "simd/pool.h"

namespace omni::kernels::simd {
extern const PoolOps pool_neon = make_pool_ops<Neon>();
}  // namespace omni::kernels::simd
