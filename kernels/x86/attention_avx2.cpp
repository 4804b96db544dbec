// The attention tiles of simd/attention.h for AVX2 + FMA3.
#define OMNI_SIMD_BODY
#include "simd/attention.h"

namespace omni::kernels::simd {
extern const AttentionOps attention_avx2 = make_attention_ops<Avx2>();
}  // namespace omni::kernels::simd
