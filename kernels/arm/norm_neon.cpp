// The normalization rows of simd/norm.h for aarch64 NEON.
#define OMNI_SIMD_BODY
#include "simd/norm.h"

namespace omni::kernels::simd {
extern const NormOps norm_neon = make_norm_ops<Neon>();
}  // namespace omni::kernels::simd
