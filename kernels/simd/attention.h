// Fused multi-head attention (graph/ops/attention.cpp) over SIMD tiles, flash-attention
// style: per (batch, head) and tile of queries, the keys go by in tiles of kKeyTile; each key
// tile's scores (Q K^T, SIMD over keys against K^T packed by the driver), their online
// softmax (running max and sum per query, earlier sums and outputs rescaled by
// exp(old max - new max)) and the weighted values (SIMD over the value dims, accumulated
// straight in Y) are done before the next tile, so no more than a tile of scores exists.
// Everything is summed in float in one fixed order (keys ascending, dims ascending), so a
// query's output does not depend on the tile it is in or on the thread that runs it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "omni/kernels/cpu_features.h"

namespace omni::kernels::simd {

// Keys per tile: a multiple of 2 vectors of every ISA (the score loop's step).
inline constexpr int64_t kKeyTile = 64;
// Queries per tile (the last tile of a head may be shorter).
inline constexpr int64_t kQueryTile = 4;

struct AttentionShape {
  int64_t seq_q = 0, seq_k = 0, batch = 0, heads = 1, key_dim = 0, value_dim = 0;
  float scale = 1.0f;
  const float* mask = nullptr;          // scores += mask[b * m0 + i * m1 + j * m2]; null: none
  int64_t mask_strides[3] = {0, 0, 0};  // along [batch * heads, seq_q, seq_k]; m2 is 0 or 1
  int64_t kt_stride = 0;                // keys per row of packed K^T: seq_k rounded up to kKeyTile
};

struct AttentionOps {
  // Y rows of queries [i0, i0 + rows) of batch n, head h (rows <= kQueryTile), from Q, V and
  // this head's K^T ([key_dim][kt_stride], zero beyond seq_k). The mask pointer in `s` is
  // the run's.
  void (*query_tile)(const AttentionShape& s, const float* q, const float* kt, const float* v, float* y, int64_t n,
                     int64_t h, int64_t i0, int64_t rows);
};

const AttentionOps* attention_ops(Isa isa);

}  // namespace omni::kernels::simd

// The templates, for the per-ISA files only (they define OMNI_SIMD_BODY).
#if defined(OMNI_SIMD_BODY)
#include "simd/vec.h"

namespace omni::kernels::simd {
namespace {

template <class V, int R>
void attention_rows(const AttentionShape& s, const float* q, const float* kt, const float* v, float* y, int64_t n,
                    int64_t h, int64_t i0) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  static_assert(kKeyTile % (2 * L) == 0, "the score loop takes two vectors at a time");
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  const int64_t qk_row = s.heads * s.key_dim, v_row = s.heads * s.value_dim, dv = s.value_dim;
  const int64_t b = n * s.heads + h;
  const float* qr[R];
  float* yr[R];
  float running_max[R], running_sum[R], correction[R];
  for (int r = 0; r < R; ++r) {
    qr[r] = q + ((i0 + r) * s.batch + n) * qk_row + h * s.key_dim;
    yr[r] = y + ((i0 + r) * s.batch + n) * v_row + h * dv;
    running_max[r] = kMinusInf;
    running_sum[r] = 0.0f;
    for (int64_t e = 0; e < dv; ++e) yr[r][e] = 0.0f;
  }
  alignas(64) float scores[R][kKeyTile];

  for (int64_t j0 = 0; j0 < s.seq_k; j0 += kKeyTile) {
    const int64_t keys = std::min<int64_t>(kKeyTile, s.seq_k - j0);
    const int vectors = static_cast<int>((keys + L - 1) / L);
    // Scores: two vectors of keys by R queries at a time, dot products over d ascending.
    for (int jv = 0; jv < vectors; jv += 2) {
      Vec acc[R][2];
      for (int r = 0; r < R; ++r) acc[r][0] = acc[r][1] = V::zero();
      const float* kp = kt + j0 + jv * L;
      for (int64_t d = 0; d < s.key_dim; ++d, kp += s.kt_stride) {
        const Vec k0 = V::loadu(kp), k1 = V::loadu(kp + L);
        for (int r = 0; r < R; ++r) {
          const Vec qd = V::set1(qr[r][d]);
          acc[r][0] = V::fma(qd, k0, acc[r][0]);
          acc[r][1] = V::fma(qd, k1, acc[r][1]);
        }
      }
      for (int r = 0; r < R; ++r) {
        V::storeu(&scores[r][jv * L], acc[r][0]);
        V::storeu(&scores[r][jv * L + L], acc[r][1]);
      }
    }
    // Online softmax per query: scale, mask, the tile's max, the new running max.
    for (int r = 0; r < R; ++r) {
      float* sr = scores[r];
      const Vec scale = V::set1(s.scale);
      const float* mask_row = s.mask ? s.mask + b * s.mask_strides[0] + (i0 + r) * s.mask_strides[1] : nullptr;
      for (int k = 0; k < vectors; ++k) {
        Vec sv = V::mul(V::loadu(sr + k * L), scale);
        if (mask_row && s.mask_strides[2] == 1) {
          const int64_t j = j0 + k * L;
          sv = V::add(sv, j + L <= s.seq_k ? V::loadu(mask_row + j)
                                           : V::load_partial(mask_row + j, static_cast<size_t>(s.seq_k - j)));
        } else if (mask_row && s.mask_strides[2] == 0) {
          sv = V::add(sv, V::set1(mask_row[0]));
        }
        V::storeu(sr + k * L, sv);
      }
      for (int64_t j = keys; j < vectors * L; ++j) sr[j] = kMinusInf;  // past the last key
      Vec tile_max = V::loadu(sr);
      for (int k = 1; k < vectors; ++k) tile_max = V::max(tile_max, V::loadu(sr + k * L));
      const float new_max = std::fmax(running_max[r], V::reduce_max(tile_max));
      if (new_max == kMinusInf) {  // every key so far masked out: nothing to add yet
        correction[r] = 1.0f;
        for (int64_t j = 0; j < vectors * L; ++j) sr[j] = 0.0f;
        continue;
      }
      correction[r] = std::exp(running_max[r] - new_max);
      running_max[r] = new_max;
      const Vec shift = V::set1(new_max);
      Vec tile_sum = V::zero();
      for (int k = 0; k < vectors; ++k) {
        const Vec p = exp<V>(V::sub(V::loadu(sr + k * L), shift));
        V::storeu(sr + k * L, p);
        tile_sum = V::add(tile_sum, p);
      }
      running_sum[r] = running_sum[r] * correction[r] + V::reduce_add(tile_sum);
    }
    // Y = Y * correction + P V: two vectors of value dims at a time, then one, then a part.
    const float* v_tile = v + (j0 * s.batch + n) * v_row + h * dv;
    const int64_t v_step = s.batch * v_row;
    auto accumulate = [&](int64_t e, auto width, size_t part) {
      constexpr int W = decltype(width)::value;
      auto load = [&](const float* p) { return part ? V::load_partial(p, part) : V::loadu(p); };
      Vec acc[R][W];
      for (int r = 0; r < R; ++r) {
        const Vec c = V::set1(correction[r]);
        for (int w = 0; w < W; ++w) acc[r][w] = V::mul(load(yr[r] + e + w * L), c);
      }
      const float* vj = v_tile + e;
      for (int64_t j = 0; j < keys; ++j, vj += v_step) {
        Vec vv[W];
        for (int w = 0; w < W; ++w) vv[w] = load(vj + w * L);
        for (int r = 0; r < R; ++r) {
          const Vec p = V::set1(scores[r][j]);
          for (int w = 0; w < W; ++w) acc[r][w] = V::fma(p, vv[w], acc[r][w]);
        }
      }
      for (int r = 0; r < R; ++r) {
        for (int w = 0; w < W; ++w)
          part ? V::store_partial(yr[r] + e + w * L, acc[r][w], part) : V::storeu(yr[r] + e + w * L, acc[r][w]);
      }
    };
    int64_t e = 0;
    for (; e + 2 * L <= dv; e += 2 * L) accumulate(e, std::integral_constant<int, 2>{}, 0);
    for (; e + L <= dv; e += L) accumulate(e, std::integral_constant<int, 1>{}, 0);
    if (e < dv) accumulate(e, std::integral_constant<int, 1>{}, static_cast<size_t>(dv - e));
  }
  // Normalize by the softmax sum (0 / 0 = NaN where every key was masked, as the reference).
  for (int r = 0; r < R; ++r) {
    const Vec sum = V::set1(running_sum[r]);
    int64_t e = 0;
    for (; e + L <= dv; e += L) V::storeu(yr[r] + e, V::div(V::loadu(yr[r] + e), sum));
    if (e < dv) {
      const size_t part = static_cast<size_t>(dv - e);
      V::store_partial(yr[r] + e, V::div(V::load_partial(yr[r] + e, part), sum), part);
    }
  }
}

template <class V>
void attention_query_tile(const AttentionShape& s, const float* q, const float* kt, const float* v, float* y, int64_t n,
                          int64_t h, int64_t i0, int64_t rows) {
  if (rows == kQueryTile) return attention_rows<V, static_cast<int>(kQueryTile)>(s, q, kt, v, y, n, h, i0);
  for (int64_t r = 0; r < rows; ++r) attention_rows<V, 1>(s, q, kt, v, y, n, h, i0 + r);
}

template <class V>
constexpr AttentionOps make_attention_ops() {
  return {attention_query_tile<V>};
}

}  // namespace
}  // namespace omni::kernels::simd
#endif  // OMNI_SIMD_BODY
