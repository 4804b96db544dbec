// The attention tiles of simd/attention.h for AVX-512.
#define OMNI_SIMD_BODY
#include "simd/attention.h"

namespace omni::kernels::simd {
extern const AttentionOps attention_avx512 = make_attention_ops<Avx512>();
}  // namespace omni::kernels::simd
