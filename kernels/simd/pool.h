// SIMD pooling over NCHW float planes: the per-ISA plane functions (one table per ISA, made
// from the templates below by kernels/x86/pool_*.cpp and kernels/arm/pool_neon.cpp) and the
// geometry the portable driver (kernels/simd/pool.cpp) prepares for them.
//
// Window pools: SIMD over output columns. A block of kLanes outputs whose every tap reads
// the input (no padding, the block inside the row) loads one vector per tap: contiguous for
// stride 1, the even lanes of two vectors for stride 2, a lane-by-lane gather otherwise; the
// last block overlaps the one before. Columns whose windows reach the padding (usually one
// at each edge) walk their taps one by one. Sums are in float, taps in
// (row, column) order; max propagates NaN and keeps the first of equal values, as the
// reference. Global pools: one plane reduced by simd::sum (fixed order) or a NaN-propagating
// vector max.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include "omni/kernels/cpu_features.h"

namespace omni::kernels::simd {

// One 2-D window pool (a 1-D pool is one of height 1): the graph/spatial.h geometry of both
// axes, flattened for the plane functions.
struct PoolGeometry {
  int64_t in_h = 1, in_w = 1, out_h = 1, out_w = 1;
  int64_t kernel_h = 1, kernel_w = 1, stride_h = 1, stride_w = 1, dilation_h = 1, dilation_w = 1;
  int64_t pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;
  bool count_include_pad = false;
  // Output columns [vector_begin, vector_end) read no padding and stay inside the row,
  // including load_even's reads (the driver computes them).
  int64_t vector_begin = 0, vector_end = 0;
};

struct PoolOps {
  // Y plane [out_h, out_w] from X plane [in_h, in_w].
  void (*max_plane)(const PoolGeometry& g, const float* x, float* y);
  void (*average_plane)(const PoolGeometry& g, const float* x, float* y);
  // The max / mean of x[0 .. n).
  float (*global_max)(const float* x, int64_t n);
  float (*global_average)(const float* x, int64_t n);
};

// The table of an ISA, or nullptr where this build has none.
const PoolOps* pool_ops(Isa isa);

}  // namespace omni::kernels::simd

// The templates, for the per-ISA files only (they define OMNI_SIMD_BODY).
#if defined(OMNI_SIMD_BODY)
#include "simd/vec.h"

namespace omni::kernels::simd {
namespace {

// Calls tap(row pointer) for every row of output row oh's window inside the input; returns
// (rows inside the input, rows inside the padded input).
template <typename Tap>
inline void for_each_window_row(const PoolGeometry& g, const float* x, int64_t oh, int64_t& rows_in,
                                int64_t& rows_padded, Tap&& tap) {
  rows_in = rows_padded = 0;
  for (int64_t kh = 0; kh < g.kernel_h; ++kh) {
    const int64_t ih = oh * g.stride_h - g.pad_top + kh * g.dilation_h;
    if (ih < -g.pad_top || ih >= g.in_h + g.pad_bottom) continue;
    ++rows_padded;
    if (ih < 0 || ih >= g.in_h) continue;
    ++rows_in;
    tap(x + ih * g.in_w);
  }
}

template <class V, bool kMax>
void pool_plane(const PoolGeometry& g, const float* x, float* y) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  constexpr float kLowest = -std::numeric_limits<float>::infinity();
  for (int64_t oh = 0; oh < g.out_h; ++oh) {
    float* y_row = y + oh * g.out_w;
    int64_t rows_in = 0, rows_padded = 0;
    // The next output row's input rows, fetched while this one is computed: the hardware
    // prefetchers alone ran the policy's 14.7 MB MaxPool at 4 GB/s (bench/, Zen 5: 4.1 -> 1.1 ms).
    if (oh + 1 < g.out_h) {
      for_each_window_row(g, x, oh + 1, rows_in, rows_padded, [&](const float* row) {
        for (int64_t i = 0; i < g.in_w; i += 16) __builtin_prefetch(row + i);  // 64-byte lines
      });
    }
    // One output column, tap by tap (edges and tails).
    auto scalar_column = [&](int64_t col) {
      float acc = kMax ? kLowest : 0.0f;
      int64_t cols_in = 0, cols_padded = 0;
      for (int64_t kw = 0; kw < g.kernel_w; ++kw) {
        const int64_t iw = col * g.stride_w - g.pad_left + kw * g.dilation_w;
        if (iw < -g.pad_left || iw >= g.in_w + g.pad_right) continue;
        ++cols_padded;
        if (iw >= 0 && iw < g.in_w) ++cols_in;
      }
      for_each_window_row(g, x, oh, rows_in, rows_padded, [&](const float* row) {
        for (int64_t kw = 0; kw < g.kernel_w; ++kw) {
          const int64_t iw = col * g.stride_w - g.pad_left + kw * g.dilation_w;
          if (iw < 0 || iw >= g.in_w) continue;
          const float v = row[iw];
          if constexpr (kMax) {
            if (v > acc || (v != v && acc == acc)) acc = v;
          } else {
            acc += v;
          }
        }
      });
      if constexpr (kMax) {
        y_row[col] = acc;
      } else {
        const int64_t count = g.count_include_pad ? rows_padded * cols_padded : rows_in * cols_in;
        y_row[col] = count ? acc / static_cast<float>(count) : 0.0f;
      }
    };
    // kLanes columns [col, col + kLanes), every tap a vector load.
    auto vector_block = [&](int64_t col) {
      Vec acc = V::set1(kMax ? kLowest : 0.0f);
      for_each_window_row(g, x, oh, rows_in, rows_padded, [&](const float* row) {
        const float* p = row + col * g.stride_w - g.pad_left;
        for (int64_t kw = 0; kw < g.kernel_w; ++kw, p += g.dilation_w) {
          Vec v;
          if (g.stride_w == 1) {
            v = V::loadu(p);
          } else if (g.stride_w == 2) {
            v = V::load_even(p);
          } else {
            float lanes[L];
            for (int l = 0; l < L; ++l) lanes[l] = p[l * g.stride_w];
            v = V::loadu(lanes);
          }
          acc = kMax ? V::max_nan(acc, v) : V::add(acc, v);
        }
      });
      if constexpr (!kMax) {
        // Vector columns read kernel_w input taps and no padding.
        const int64_t count = (g.count_include_pad ? rows_padded : rows_in) * g.kernel_w;
        acc = count ? V::div(acc, V::set1(static_cast<float>(count))) : V::zero();
      }
      V::storeu(y_row + col, acc);
    };
    const bool vectors = g.vector_end - g.vector_begin >= L;
    for (int64_t ow = 0; ow < (vectors ? g.vector_begin : g.out_w); ++ow) scalar_column(ow);
    if (!vectors) continue;
    // Whole blocks; the last one ends at vector_end, overlapping the one before (recomputing
    // its columns to the same bits) instead of leaving a tail to the scalar loop.
    for (int64_t ow = g.vector_begin;; ow += L) {
      const int64_t col = std::min(ow, g.vector_end - L);
      vector_block(col);
      if (col + L >= g.vector_end) break;
    }
    for (int64_t ow = g.vector_end; ow < g.out_w; ++ow) scalar_column(ow);
  }
}

template <class V>
float global_max(const float* x, int64_t n) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  constexpr float kLowest = -std::numeric_limits<float>::infinity();
  Vec acc[2] = {V::set1(kLowest), V::set1(kLowest)};
  int64_t i = 0;
  for (; i + 2 * L <= n; i += 2 * L) {
    acc[0] = V::max_nan(acc[0], V::loadu(x + i));
    acc[1] = V::max_nan(acc[1], V::loadu(x + i + L));
  }
  float lanes[L];
  V::storeu(lanes, V::max_nan(acc[0], acc[1]));
  float best = kLowest;
  for (int l = 0; l < L; ++l) {
    if (lanes[l] > best || (lanes[l] != lanes[l] && best == best)) best = lanes[l];
  }
  for (; i < n; ++i) {
    if (x[i] > best || (x[i] != x[i] && best == best)) best = x[i];
  }
  return best;
}

template <class V>
float global_average(const float* x, int64_t n) {
  return n ? sum<V>(x, n) / static_cast<float>(n) : 0.0f;
}

template <class V>
constexpr PoolOps make_pool_ops() {
  return {pool_plane<V, true>, pool_plane<V, false>, global_max<V>, global_average<V>};
}

}  // namespace
}  // namespace omni::kernels::simd
#endif  // OMNI_SIMD_BODY
