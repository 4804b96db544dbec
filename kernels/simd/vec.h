// Vector operations for the SIMD kernels of kernels/simd/ (pooling, attention, norms,
// elementwise) and the SGEMM micro-kernels (gemm/sgemm_tile.h), one small struct per ISA, and
// the math written once over them. Include only from the per-ISA files (kernels/x86/*_avx2.cpp,
// *_avx512.cpp, kernels/arm/*_neon.cpp): each struct exists only where its file's -m flags
// enable the ISA.
//
// Every struct V has: Vec, Mask, kLanes; zero(), set1(f), broadcast(p) = set1(*p) (one load
// into every lane), load(p) (p aligned to a whole vector), loadu(p), storeu(p, v),
// load_partial(p, n) / store_partial(p, v, n) (the first n < kLanes lanes, touching nothing
// beyond them; missing lanes read 0), load_even(p) = {p[0], p[2], ..., p[2 * (kLanes - 1)]}
// (reads p[0 .. 2 * kLanes - 2] only), load_range(p, lo, hi) (lanes [lo, hi) from p[lane],
// the others 0, touching no other memory), first_lanes(n) (a mask of lanes [0, n)); add, sub,
// mul, div, max (a > b ? a : b), min (a < b ? a : b), max_nan(acc, v) (the max where a NaN
// in either makes NaN), fma(a, b, c) = a * b + c (one rounding), floor, less(a, b),
// greater(a, b), select(m, a, b) = m ? a : b, pow2i(n) = 2^n for integral n in [-127, 127],
// and the horizontal reduce_add / reduce_max, each one fixed sequence of instructions (so the
// same inputs give the same bits); and kLaneFma, true where the ISA multiplies by one lane of
// a vector directly (NEON), with fma_lane<L>(c, b, a) = c + b * a[L] there. Operand = Vec:
// V is the float32 GEMM tile's operand policy (gemm/sgemm_tile.h).
//
// The bf16 GEMM's packed words (32 bits: the bfloat16 pair of one k step, k even in the low
// half): x86 structs have Words, load_words(p) (kLanes words, p aligned), broadcast_word(p)
// (the word at p in every lane), and low_bf16(w) / high_bf16(w), the lanes' pairs widened to
// float32 (exact: a bfloat16 is a float32's top half), bf16_bits(v) (each lane rounded as
// BFloat16::from_float: to nearest even, a NaN quieted with its payload's top bits; in the
// lane's low half), bf16_pairs(even, odd) (the words of the lanes' pairs), narrow_words(a, b)
// (the low halves of a's lanes then b's, two to a word) and from_words(w) (the same bits as a
// Vec). Bf16PairsWidened<V> and Avx512Bf16Pairs, at the end, are the bf16 operand policies;
// store_bf16_pairs<V> packs two float32 rows of k, store_bf16_row_pairs<V> one row along k.
//
// Every Vec is a GCC vector type, so the arithmetic operators work on it too (the Winograd
// transforms, gemm/winograd_transform.h, are written with them), and Shuffles<V> permutes the
// lanes of two vectors in one instruction.
//
// Everything is in an anonymous namespace: each ISA file compiles its own copy, so no
// function compiled with wider ISA flags can be merged into a narrower file by the linker.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>

#if defined(__x86_64__)
#include <immintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace omni::kernels::simd {
namespace {

#if defined(__AVX2__) && defined(__FMA__)
struct Avx2 {
  using Vec = __m256;
  using Operand = Vec;
  using Mask = __m256;
  using Words = __m256i;
  static constexpr int kLanes = 8;
  static constexpr bool kLaneFma = false;
  static Vec zero() { return _mm256_setzero_ps(); }
  static Vec set1(float f) { return _mm256_set1_ps(f); }
  static Vec broadcast(const float* p) { return _mm256_broadcast_ss(p); }
  static Vec load(const float* p) { return _mm256_load_ps(p); }
  static Vec loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void storeu(float* p, Vec v) { _mm256_storeu_ps(p, v); }
  static __m256i lane_mask(size_t n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static Vec load_partial(const float* p, size_t n) { return _mm256_maskload_ps(p, lane_mask(n)); }
  static Vec load_range(const float* p, size_t lo, size_t hi) {
    return _mm256_maskload_ps(p, _mm256_andnot_si256(lane_mask(lo), lane_mask(hi)));
  }
  static Mask first_lanes(size_t n) { return _mm256_castsi256_ps(lane_mask(n)); }
  static void store_partial(float* p, Vec v, size_t n) { _mm256_maskstore_ps(p, lane_mask(n), v); }
  static Vec load_even(const float* p) {
    // Lanes 0..6 of the second load (p[8..14]) keep the read inside p[0..14].
    const Vec lo = _mm256_loadu_ps(p);
    const Vec hi = _mm256_maskload_ps(p + 8, lane_mask(7));
    const Vec even = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));  // lo0 lo2 hi0 hi2 | lo4 lo6 hi4 hi6
    return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(even), _MM_SHUFFLE(3, 1, 2, 0)));
  }
  static Vec add(Vec a, Vec b) { return _mm256_add_ps(a, b); }
  static Vec sub(Vec a, Vec b) { return _mm256_sub_ps(a, b); }
  static Vec mul(Vec a, Vec b) { return _mm256_mul_ps(a, b); }
  static Vec div(Vec a, Vec b) { return _mm256_div_ps(a, b); }
  static Vec max(Vec a, Vec b) { return _mm256_max_ps(a, b); }
  static Vec min(Vec a, Vec b) { return _mm256_min_ps(a, b); }
  static Vec max_nan(Vec acc, Vec v) {
    // maxps(v, acc) keeps a NaN acc; a NaN v is taken explicitly.
    return _mm256_blendv_ps(_mm256_max_ps(v, acc), v, _mm256_cmp_ps(v, v, _CMP_UNORD_Q));
  }
  static Vec fma(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
  static Words load_words(const float* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
  static Words broadcast_word(const float* p) { return _mm256_castps_si256(_mm256_broadcast_ss(p)); }
  static Vec low_bf16(Words w) { return _mm256_castsi256_ps(_mm256_slli_epi32(w, 16)); }
  static Vec high_bf16(Words w) {
    return _mm256_castsi256_ps(_mm256_and_si256(w, _mm256_set1_epi32(static_cast<int>(0xffff0000u))));
  }
  static Words bf16_bits(Vec v) {  // each lane's bfloat16, in its low half
    const __m256i x = _mm256_castps_si256(v);
    const __m256i lowest_kept = _mm256_and_si256(_mm256_srli_epi32(x, 16), _mm256_set1_epi32(1));
    const __m256i rounded =
        _mm256_srli_epi32(_mm256_add_epi32(x, _mm256_add_epi32(lowest_kept, _mm256_set1_epi32(0x7fff))), 16);
    const __m256i nan =
        _mm256_cmpgt_epi32(_mm256_and_si256(x, _mm256_set1_epi32(0x7fffffff)), _mm256_set1_epi32(0x7f800000));
    const __m256i quiet = _mm256_or_si256(_mm256_srli_epi32(x, 16), _mm256_set1_epi32(0x40));
    return _mm256_blendv_epi8(rounded, quiet, nan);
  }
  static Words bf16_pairs(Vec even, Vec odd) {
    return _mm256_or_si256(bf16_bits(even), _mm256_slli_epi32(bf16_bits(odd), 16));
  }
  static Words narrow_words(Words a, Words b) {  // a's low halves, then b's, two to a word
    return _mm256_permute4x64_epi64(_mm256_packus_epi32(a, b), 0xd8);
  }
  static Vec from_words(Words w) { return _mm256_castsi256_ps(w); }
  static Vec floor(Vec a) { return _mm256_floor_ps(a); }
  static Mask less(Vec a, Vec b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
  static Mask greater(Vec a, Vec b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
  static Vec select(Mask m, Vec a, Vec b) { return _mm256_blendv_ps(b, a, m); }
  static Vec pow2i(Vec n) {
    return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23));
  }
  static __m128 halves_add(Vec v) { return _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1)); }
  static float reduce_add(Vec v) {
    __m128 s = halves_add(v);
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
  static float reduce_max(Vec v) {
    __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_max_ps(s, _mm_movehl_ps(s, s));
    s = _mm_max_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
};
#endif

#if defined(__AVX512F__)
struct Avx512 {
  using Vec = __m512;
  using Operand = Vec;
  using Mask = __mmask16;
  using Words = __m512i;
  static constexpr int kLanes = 16;
  static constexpr __mmask16 kAll = 0xffff;
  static constexpr bool kLaneFma = false;
  static Vec zero() { return _mm512_setzero_ps(); }
  static Vec set1(float f) { return _mm512_set1_ps(f); }
  static Vec broadcast(const float* p) { return _mm512_set1_ps(*p); }  // vbroadcastss from memory
  static Vec load(const float* p) { return _mm512_load_ps(p); }
  static Vec loadu(const float* p) { return _mm512_loadu_ps(p); }
  static void storeu(float* p, Vec v) { _mm512_storeu_ps(p, v); }
  static __mmask16 lane_mask(size_t n) { return static_cast<__mmask16>((1u << n) - 1); }
  static Vec load_partial(const float* p, size_t n) { return _mm512_maskz_loadu_ps(lane_mask(n), p); }
  static Vec load_range(const float* p, size_t lo, size_t hi) {
    return _mm512_maskz_loadu_ps(static_cast<__mmask16>(lane_mask(hi) & ~lane_mask(lo)), p);
  }
  static Mask first_lanes(size_t n) { return lane_mask(n); }
  static void store_partial(float* p, Vec v, size_t n) { _mm512_mask_storeu_ps(p, lane_mask(n), v); }
  static Vec load_even(const float* p) {
    const Vec lo = _mm512_loadu_ps(p);
    const Vec hi = _mm512_maskz_loadu_ps(lane_mask(15), p + 16);
    const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    return _mm512_permutex2var_ps(lo, even, hi);
  }
  static Vec add(Vec a, Vec b) { return _mm512_add_ps(a, b); }
  static Vec sub(Vec a, Vec b) { return _mm512_sub_ps(a, b); }
  static Vec mul(Vec a, Vec b) { return _mm512_mul_ps(a, b); }
  static Vec div(Vec a, Vec b) { return _mm512_div_ps(a, b); }
  static Vec max(Vec a, Vec b) { return _mm512_mask_max_ps(a, kAll, a, b); }
  static Vec min(Vec a, Vec b) { return _mm512_mask_min_ps(a, kAll, a, b); }
  static Vec max_nan(Vec acc, Vec v) {
    return _mm512_mask_mov_ps(max(v, acc), _mm512_cmp_ps_mask(v, v, _CMP_UNORD_Q), v);
  }
  static Vec fma(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
  static Words load_words(const float* p) { return _mm512_load_si512(p); }
  static Words broadcast_word(const float* p) { return _mm512_castps_si512(_mm512_set1_ps(*p)); }
  static Vec low_bf16(Words w) { return _mm512_castsi512_ps(_mm512_maskz_slli_epi32(kAll, w, 16)); }
  static Vec high_bf16(Words w) {
    return _mm512_castsi512_ps(_mm512_maskz_and_epi32(kAll, w, _mm512_set1_epi32(static_cast<int>(0xffff0000u))));
  }
  static Words bf16_bits(Vec v) {  // each lane's bfloat16, in its low half
    const __m512i x = _mm512_castps_si512(v);
    const __m512i lowest_kept =
        _mm512_maskz_and_epi32(kAll, _mm512_maskz_srli_epi32(kAll, x, 16), _mm512_set1_epi32(1));
    const __m512i sum =
        _mm512_maskz_add_epi32(kAll, x, _mm512_maskz_add_epi32(kAll, lowest_kept, _mm512_set1_epi32(0x7fff)));
    const __mmask16 nan = _mm512_cmpgt_epi32_mask(_mm512_maskz_and_epi32(kAll, x, _mm512_set1_epi32(0x7fffffff)),
                                                  _mm512_set1_epi32(0x7f800000));
    const __m512i quiet = _mm512_maskz_or_epi32(kAll, _mm512_maskz_srli_epi32(kAll, x, 16), _mm512_set1_epi32(0x40));
    return _mm512_mask_mov_epi32(_mm512_maskz_srli_epi32(kAll, sum, 16), nan, quiet);
  }
  static Words bf16_pairs(Vec even, Vec odd) {
    return _mm512_maskz_or_epi32(kAll, bf16_bits(even), _mm512_maskz_slli_epi32(kAll, bf16_bits(odd), 16));
  }
  static Words narrow_words(Words a, Words b) {  // a's low halves, then b's, two to a word
    const __m512i zero = _mm512_setzero_si512();
    const __m512i low = _mm512_mask_inserti64x4(zero, 0xff, zero, _mm512_maskz_cvtepi32_epi16(kAll, a), 0);
    return _mm512_mask_inserti64x4(low, 0xff, low, _mm512_maskz_cvtepi32_epi16(kAll, b), 1);
  }
  static Vec from_words(Words w) { return _mm512_castsi512_ps(w); }
  // Masked or zero-masked forms throughout: GCC 12's plain ones start from an undefined
  // register and warn (-Wmaybe-uninitialized).
  static Vec floor(Vec a) { return _mm512_mask_roundscale_ps(a, kAll, a, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC); }
  static Mask less(Vec a, Vec b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
  static Mask greater(Vec a, Vec b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
  static Vec select(Mask m, Vec a, Vec b) { return _mm512_mask_blend_ps(m, b, a); }
  static Vec pow2i(Vec n) {
    const __m512i biased = _mm512_add_epi32(_mm512_maskz_cvtps_epi32(kAll, n), _mm512_set1_epi32(127));
    return _mm512_castsi512_ps(_mm512_maskz_slli_epi32(kAll, biased, 23));
  }
  template <int kHalf>
  static __m256 half(Vec v) {
    return _mm512_maskz_extractf32x8_ps(0xff, v, kHalf);
  }
  static float reduce_add(Vec v) { return Avx2::reduce_add(_mm256_add_ps(half<0>(v), half<1>(v))); }
  static float reduce_max(Vec v) { return Avx2::reduce_max(_mm256_max_ps(half<0>(v), half<1>(v))); }
};
#endif

#if defined(__aarch64__)
struct Neon {
  using Vec = float32x4_t;
  using Operand = Vec;
  using Mask = uint32x4_t;
  static constexpr int kLanes = 4;
  static constexpr bool kLaneFma = true;
  static Vec zero() { return vdupq_n_f32(0.0f); }
  static Vec set1(float f) { return vdupq_n_f32(f); }
  static Vec broadcast(const float* p) { return vld1q_dup_f32(p); }
  static Vec load(const float* p) { return vld1q_f32(p); }
  static Vec loadu(const float* p) { return vld1q_f32(p); }
  static void storeu(float* p, Vec v) { vst1q_f32(p, v); }
  // No lane masks on NEON: partial vectors go through a stack copy (tails only).
  static Vec load_partial(const float* p, size_t n) {
    float lanes[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (size_t i = 0; i < n; ++i) lanes[i] = p[i];
    return vld1q_f32(lanes);
  }
  static Vec load_range(const float* p, size_t lo, size_t hi) {
    float lanes[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (size_t i = lo; i < hi; ++i) lanes[i] = p[i];
    return vld1q_f32(lanes);
  }
  static void store_partial(float* p, Vec v, size_t n) {
    float lanes[4];
    vst1q_f32(lanes, v);
    for (size_t i = 0; i < n; ++i) p[i] = lanes[i];
  }
  static Mask first_lanes(size_t n) {
    const uint32_t lanes[4] = {0, 1, 2, 3};
    return vcltq_u32(vld1q_u32(lanes), vdupq_n_u32(static_cast<uint32_t>(n)));
  }
  static Vec load_even(const float* p) {
    // p[0..3] and p[3..6]: lanes 0, 2 of the first and 1, 3 of the second (p[7] unread).
    return vuzp1q_f32(vld1q_f32(p), vextq_f32(vld1q_f32(p + 3), vld1q_f32(p + 3), 1));
  }
  static Vec add(Vec a, Vec b) { return vaddq_f32(a, b); }
  static Vec sub(Vec a, Vec b) { return vsubq_f32(a, b); }
  static Vec mul(Vec a, Vec b) { return vmulq_f32(a, b); }
  static Vec div(Vec a, Vec b) { return vdivq_f32(a, b); }
  static Vec max(Vec a, Vec b) { return vbslq_f32(vcgtq_f32(a, b), a, b); }
  static Vec min(Vec a, Vec b) { return vbslq_f32(vcltq_f32(a, b), a, b); }
  static Vec max_nan(Vec acc, Vec v) { return vmaxq_f32(acc, v); }  // FMAX propagates NaN
  static Vec fma(Vec a, Vec b, Vec c) { return vfmaq_f32(c, a, b); }
  template <int L>
  static Vec fma_lane(Vec c, Vec b, Vec a) {
    return vfmaq_laneq_f32(c, b, a, L);
  }
  static Vec floor(Vec a) { return vrndmq_f32(a); }
  static Mask less(Vec a, Vec b) { return vcltq_f32(a, b); }
  static Mask greater(Vec a, Vec b) { return vcgtq_f32(a, b); }
  static Vec select(Mask m, Vec a, Vec b) { return vbslq_f32(m, a, b); }
  static Vec pow2i(Vec n) {
    return vreinterpretq_f32_s32(vshlq_n_s32(vaddq_s32(vcvtq_s32_f32(n), vdupq_n_s32(127)), 23));
  }
  static float reduce_add(Vec v) {
    const float32x2_t s = vadd_f32(vget_low_f32(v), vget_high_f32(v));
    return vget_lane_f32(s, 0) + vget_lane_f32(s, 1);
  }
  static float reduce_max(Vec v) {
    const float32x2_t s = vpmax_f32(vget_low_f32(v), vget_high_f32(v));
    return vget_lane_f32(vpmax_f32(s, s), 0);
  }
};
#endif

#if defined(__x86_64__)
// The bf16 GEMM tile's operand policy where the CPU lacks vdpbf16ps: a k step's pairs widened
// to float32, then c + odd product, then + even product, each an FMA of exact products: what
// vdpbf16ps computes, apart from its flushing of denormal inputs and results to zero.
template <class V>
struct Bf16PairsWidened {
  struct Operand {
    typename V::Vec low, high;
  };
  static Operand widen(typename V::Words w) { return {V::low_bf16(w), V::high_bf16(w)}; }
  static Operand load(const float* p) { return widen(V::load_words(p)); }
  static Operand broadcast(const float* p) { return widen(V::broadcast_word(p)); }
  static typename V::Vec fma(const Operand& a, const Operand& b, typename V::Vec c) {
    return V::fma(a.low, b.low, V::fma(a.high, b.high, c));
  }
};
#endif

#if defined(__x86_64__)
// The bf16 GEMM's packing of two float32 rows of k: n words (the pairs (even[i], odd[i])) at out.
template <class V>
inline void store_bf16_pairs(const float* even, const float* odd, size_t n, float* out) {
  size_t i = 0;
  for (; i + V::kLanes <= n; i += V::kLanes) {
    V::storeu(out + i, V::from_words(V::bf16_pairs(V::loadu(even + i), V::loadu(odd + i))));
  }
  if (i < n) {
    const auto words = V::bf16_pairs(V::load_partial(even + i, n - i), V::load_partial(odd + i, n - i));
    V::store_partial(out + i, V::from_words(words), n - i);
  }
}

// The bf16 GEMM's packing of one float32 row along k: n words, the pairs (in[2i], in[2i + 1])
// with in[j] = 0 for j >= floats (floats >= 2n - 1: an odd K's last pair), at out.
template <class V>
inline void store_bf16_row_pairs(const float* in, size_t floats, size_t n, float* out) {
  constexpr size_t kLanes = V::kLanes;
  auto load = [&](size_t at) {  // kLanes floats from in + at, zeros past `floats`
    if (at + kLanes <= floats) return V::loadu(in + at);
    return at < floats ? V::load_partial(in + at, floats - at) : V::zero();
  };
  for (size_t i = 0; i < n; i += kLanes) {
    const auto words = V::narrow_words(V::bf16_bits(load(2 * i)), V::bf16_bits(load(2 * i + kLanes)));
    if (i + kLanes <= n) {
      V::storeu(out + i, V::from_words(words));
    } else {
      V::store_partial(out + i, V::from_words(words), n - i);
    }
  }
}
#endif

#if defined(__AVX512BF16__)
// The bf16 GEMM tile's operand policy on AVX512-BF16: one vdpbf16ps per k step and vector.
struct Avx512Bf16Pairs {
  using Operand = __m512bh;
  static Operand load(const float* p) { return reinterpret_cast<Operand>(_mm512_load_si512(p)); }
  static Operand broadcast(const float* p) {
    return reinterpret_cast<Operand>(_mm512_castps_si512(_mm512_set1_ps(*p)));
  }
  static __m512 fma(Operand a, Operand b, __m512 c) { return _mm512_dpbf16_ps(c, a, b); }
};
#endif

#if defined(__AVX512VNNI__)
// The int8 GEMM tile's operand policies on AVX512-VNNI: one vpdpbusd per k step and vector
// (A's quad broadcast, 16 quads of B: four products each, added to int32 sums in the bits of
// the float accumulators); kUnsignedA: A holds the unsigned quads (the activations), else B.
template <bool kUnsignedA>
struct Avx512VnniQuads {
  using Operand = __m512i;
  static constexpr bool kIntegerSums = true;
  static Operand load(const float* p) { return _mm512_load_si512(p); }
  static Operand broadcast(const float* p) { return _mm512_castps_si512(_mm512_set1_ps(*p)); }
  static __m512 fma(Operand a, Operand b, __m512 c) {
    const __m512i sums = _mm512_castps_si512(c);
    return _mm512_castsi512_ps(kUnsignedA ? _mm512_dpbusd_epi32(sums, a, b) : _mm512_dpbusd_epi32(sums, b, a));
  }
  // The first rows x cols of a dense tile (row_floats apart) of int32 sums: float(sum +
  // row_offset[r] + col_offset[c]) * col_scale[c], in place (a null offset adds 0, a null
  // scale multiplies by 1).
  static void dequantize(float* tile, size_t row_floats, size_t rows, size_t cols, const int32_t* row_offset,
                         const int32_t* col_offset, const float* col_scale) {
    for (size_t col = 0; col < cols; col += 16) {
      const __mmask16 m = cols - col >= 16 ? __mmask16{0xffff} : static_cast<__mmask16>((1u << (cols - col)) - 1);
      const __m512i o = col_offset ? _mm512_maskz_loadu_epi32(m, col_offset + col) : _mm512_setzero_si512();
      const __m512 sc = col_scale ? _mm512_maskz_loadu_ps(m, col_scale + col) : _mm512_set1_ps(1.0f);
      for (size_t r = 0; r < rows; ++r) {
        float* t = tile + r * row_floats + col;
        __m512i sums = _mm512_add_epi32(_mm512_castps_si512(_mm512_loadu_ps(t)), o);
        if (row_offset) sums = _mm512_add_epi32(sums, _mm512_set1_epi32(row_offset[r]));
        _mm512_storeu_ps(t, _mm512_mul_ps(_mm512_maskz_cvtepi32_ps(Avx512::kAll, sums), sc));
      }
    }
  }
};

// quantize_int8(x * inv) + 128 of 16 floats, as bytes (masked forms: see Avx512).
inline __m128i u8_quantized(__m512 x, __m512 inv) {
  const __m512 v = Avx512::min(Avx512::max(_mm512_mul_ps(x, inv), _mm512_set1_ps(-127.0f)), _mm512_set1_ps(127.0f));
  const __m512i q = _mm512_maskz_cvtps_epi32(Avx512::kAll, v);
  return _mm_xor_si128(_mm512_maskz_cvtepi32_epi8(Avx512::kAll, q), _mm_set1_epi8(static_cast<char>(0x80)));
}

// The int8 GEMM's packing of one float32 row along k (SgemmMicroKernelInfo::pack_row_quads):
// 16 floats at a time quantized (quantize_int8: multiply, vmaxps, vminps, round to nearest
// even), narrowed to bytes and offset by 128: four words.
inline void store_u8_row_quads(const float* in, size_t floats, size_t n, float inv_scale, float* out) {
  const __m512 inv = _mm512_set1_ps(inv_scale);
  for (size_t i = 0; i < n; i += 4) {  // words i .. i + 3: floats 4i .. 4i + 15
    const size_t at = 4 * i;
    const __m512 x = at + 16 <= floats ? _mm512_loadu_ps(in + at)
                     : at < floats ? _mm512_maskz_loadu_ps(static_cast<__mmask16>((1u << (floats - at)) - 1), in + at)
                                   : _mm512_setzero_ps();
    const size_t words = std::min<size_t>(4, n - i);
    _mm_mask_storeu_epi32(out + i, static_cast<__mmask8>((1u << words) - 1), u8_quantized(x, inv));
  }
}

// And of four float32 rows of k (SgemmMicroKernelInfo::pack_quads; a null row is zeros): 16
// columns at a time, the four rows' bytes interleaved into the columns' words.
inline void store_u8_quads(const float* const rows[4], size_t n, float inv_scale, float* out) {
  const __m512 inv = _mm512_set1_ps(inv_scale);
  for (size_t i = 0; i < n; i += 16) {
    const __mmask16 m = n - i >= 16 ? __mmask16{0xffff} : static_cast<__mmask16>((1u << (n - i)) - 1);
    __m512i word = _mm512_setzero_si512();
    for (int j = 0; j < 4; ++j) {
      const __m512 x = rows[j] ? _mm512_maskz_loadu_ps(m, rows[j] + i) : _mm512_setzero_ps();
      const __m512i bytes = _mm512_maskz_cvtepu8_epi32(Avx512::kAll, u8_quantized(x, inv));
      word = _mm512_or_si512(word, _mm512_maskz_slli_epi32(Avx512::kAll, bytes, 8 * j));
    }
    _mm512_mask_storeu_epi32(out + i, m, word);
  }
}
#endif

// Lane permutations of the concatenation (a, b) of two vectors, each one shuffle instruction
// (__builtin_shufflevector, GCC >= 12 and clang, with a constexpr lane map f: lane i of the
// result is lane f(i) of (a, b)): the even lanes, the odd lanes, a and b interleaved from
// their first or second halves, and a shifted down one lane with b[kExtra] last.
template <class V>
struct Shuffles {
  using Vec = typename V::Vec;
  static constexpr int L = V::kLanes;
  template <class F, int... I>
  __attribute__((always_inline)) static Vec shuffle(Vec a, Vec b, F, std::integer_sequence<int, I...>) {
    return __builtin_shufflevector(a, b, F{}(I)...);
  }
  template <class F>
  __attribute__((always_inline)) static Vec shuffle(Vec a, Vec b, F f) {
    return shuffle(a, b, f, std::make_integer_sequence<int, L>{});
  }
  __attribute__((always_inline)) static Vec evens(Vec a, Vec b) {
    return shuffle(a, b, [](int i) { return 2 * i; });
  }
  __attribute__((always_inline)) static Vec odds(Vec a, Vec b) {
    return shuffle(a, b, [](int i) { return 2 * i + 1; });
  }
  __attribute__((always_inline)) static Vec zip_lo(Vec a, Vec b) {
    return shuffle(a, b, [](int i) { return i / 2 + (i % 2) * L; });
  }
  __attribute__((always_inline)) static Vec zip_hi(Vec a, Vec b) {
    return shuffle(a, b, [](int i) { return L / 2 + i / 2 + (i % 2) * L; });
  }
  template <int kExtra>
  __attribute__((always_inline)) static Vec shift_in(Vec a, Vec b) {
    return shuffle(a, b, [](int i) { return i < L - 1 ? i + 1 : L + kExtra; });
  }
};

// exp(x), Cephes' single-precision polynomial: x = n ln2 + r (Cody-Waite, |r| <= ln2 / 2),
// exp(r) by a degree-7 polynomial, times 2^n applied in two halves (so results between
// FLT_MIN and FLT_MAX, and the gradual underflow below, are all reached). Relative error
// below 3e-7 (2.5 ulp) wherever the result is at least FLT_MIN (x >= -87.33; the tests
// measure it against std::exp); below that the result is denormal or 0, off by at most
// 2^-149 absolute. x > 88.73 gives +inf, x < -104 gives 0, NaN gives NaN.
template <class V>
inline typename V::Vec exp(typename V::Vec x) {
  using Vec = typename V::Vec;
  const Vec hi = V::set1(88.7228394f), lo = V::set1(-104.0f);
  const Vec clamped = V::min(hi, V::max(lo, x));  // a NaN x stays NaN (the second operand)
  const Vec n = V::floor(V::fma(clamped, V::set1(1.44269504088896341f), V::set1(0.5f)));
  Vec r = V::fma(n, V::set1(-0.693359375f), clamped);
  r = V::fma(n, V::set1(2.12194440e-4f), r);
  Vec p = V::set1(1.9875691500e-4f);
  p = V::fma(p, r, V::set1(1.3981999507e-3f));
  p = V::fma(p, r, V::set1(8.3334519073e-3f));
  p = V::fma(p, r, V::set1(4.1665795894e-2f));
  p = V::fma(p, r, V::set1(1.6666665459e-1f));
  p = V::fma(p, r, V::set1(5.0000001201e-1f));
  p = V::fma(p, V::mul(r, r), V::add(r, V::set1(1.0f)));
  // n in [-150, 128]: 2^(n/2) * 2^(n - n/2), each factor a normal float.
  const Vec half = V::floor(V::mul(n, V::set1(0.5f)));
  Vec y = V::mul(V::mul(p, V::pow2i(half)), V::pow2i(V::sub(n, half)));
  y = V::select(V::greater(x, hi), V::set1(std::numeric_limits<float>::infinity()), y);
  return V::select(V::less(x, lo), V::zero(), y);
}

// Sum of f(a[i]) over [0, n) in a fixed order: four vector accumulators over whole blocks,
// the tail in a partial vector (its missing lanes masked to 0 after f), combined
// (0 + 1) + (2 + 3), then reduce_add. f maps a Vec to a Vec.
template <class V, class F>
inline float sum(const float* a, int64_t n, F&& f) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  Vec acc[4] = {V::zero(), V::zero(), V::zero(), V::zero()};
  int64_t i = 0;
  for (; i + 4 * L <= n; i += 4 * L) {
    for (int k = 0; k < 4; ++k) acc[k] = V::add(acc[k], f(V::loadu(a + i + k * L)));
  }
  for (; i + L <= n; i += L) acc[0] = V::add(acc[0], f(V::loadu(a + i)));
  if (i < n) {
    const size_t part = static_cast<size_t>(n - i);
    acc[1] = V::add(acc[1], V::select(V::first_lanes(part), f(V::load_partial(a + i, part)), V::zero()));
  }
  return V::reduce_add(V::add(V::add(acc[0], acc[1]), V::add(acc[2], acc[3])));
}

template <class V>
inline float sum(const float* a, int64_t n) {
  return sum<V>(a, n, [](typename V::Vec v) { return v; });
}

}  // namespace
}  // namespace omni::kernels::simd
