// The elementwise rows of simd/elementwise.h for aarch64 NEON.
#define OMNI_SIMD_BODY
#include "simd/elementwise.h"

namespace omni::kernels::simd {
extern const ElementwiseOps elementwise_neon = make_elementwise_ops<Neon>();
}  // namespace omni::kernels::simd
