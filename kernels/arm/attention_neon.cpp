// The attention tiles of simd/attention.h for aarch64 NEON.
#define OMNI_SIMD_BODY
#include "simd/attention.h"

namespace omni::kernels::simd {
extern const AttentionOps attention_neon = make_attention_ops<Neon>();
}  // namespace omni::kernels::simd
