// Winograd F(4x4, 3x3) transforms (Lavin & Gray 2016): a 4 x 4 output tile of a 3x3
// stride-1 convolution from a 6 x 6 input tile d as
//   Y = A^T [ (G g G^T) (.) (B^T d B) ] A
// with the usual points 0, +-1, +-2 and infinity:
//   B^T = [4  0 -5  0 1 0]   G = [ 1/4     0     0]   A^T = [1 1  1 1  1 0]
//         [0 -4 -4  1 1 0]       [-1/6  -1/6  -1/6]         [0 1 -1 2 -2 0]
//         [0  4 -4 -1 1 0]       [-1/6   1/6  -1/6]         [0 1  1 4  4 0]
//         [0 -2 -1  2 1 0]       [1/24  1/12   1/6]         [0 1 -1 8 -8 1]
//         [0  2 -1 -2 1 0]       [1/24 -1/12   1/6]
//         [0  4  0 -5 0 1]       [   0     0     1]
// Transform point p = 6 r + q is row r (height), column q (width) of the 6 x 6 product.
//
// The input and output transforms work on segments of up to L consecutive tiles of one tile
// row, one tile per vector lane: templates over a simd/vec.h struct (its masked loads and
// stores, Shuffles, and the Vec operators), which kernels/x86/winograd_f43_*.cpp and
// kernels/arm/winograd_f43_neon.cpp instantiate under their own -m flags (they define
// OMNI_SIMD_BODY, as the other simd/ kernels' files do). Tiles l of a segment start 4 l
// columns apart, so the windows' columns are the input row split by column mod 4 (shuffles),
// and the outputs' columns interleave back into contiguous rows: no scalar gathers or
// scatters. The weight transform runs once at load, in double.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "omni/kernels/cpu_features.h"

namespace omni::kernels::gemm {

// One segment of n <= L consecutive tiles of one tile row, for one channel: the 6 x 6 windows
// start at (y0, x0 + 4 l) of the plane (in_h x in_w, rows and columns outside it read as the
// zero padding). The transformed tiles go to v + p * point_stride + l (the first n lanes).
struct WinogradInputSegment {
  const float* plane = nullptr;
  int64_t in_h = 0, in_w = 0, y0 = 0, x0 = 0;
  int n = 0;
  float* v = nullptr;
  size_t point_stride = 0;
};

// One segment of n tiles for one filter: point p of tile l at m[p * point_stride + l] (lanes
// past n are read and ignored). Writes Y = A^T M A + bias (+ residual) (ReLU), the first
// `rows` rows and `cols` columns of the 4 x 4n outputs, at y (row stride out_w); residual has
// y's layout.
struct WinogradOutputSegment {
  const float* m = nullptr;
  size_t point_stride = 0;
  int n = 0;
  float bias = 0.0f;
  float* y = nullptr;
  const float* residual = nullptr;
  int64_t out_w = 0;
  int rows = 0, cols = 0;
  bool relu = false;
};

// The vector transforms of one ISA (L = lanes tiles at a time).
struct WinogradF43Transforms {
  Isa isa = Isa::kReference;
  int lanes = 0;
  void (*input)(const WinogradInputSegment&) = nullptr;
  void (*output)(const WinogradOutputSegment&) = nullptr;
};

#if defined(__x86_64__)
extern const WinogradF43Transforms winograd_f43_avx2;
extern const WinogradF43Transforms winograd_f43_avx512;
#endif
#if defined(__aarch64__)
extern const WinogradF43Transforms winograd_f43_neon;
#endif

// G g G^T of one 3x3 filter g (row-major) into u[36] (point p = 6 r + q).
inline void winograd_f43_weight_transform(const float* g, float* u) {
  constexpr double kG[6][3] = {{1.0 / 4, 0, 0},
                               {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                               {-1.0 / 6, 1.0 / 6, -1.0 / 6},
                               {1.0 / 24, 1.0 / 12, 1.0 / 6},
                               {1.0 / 24, -1.0 / 12, 1.0 / 6},
                               {0, 0, 1}};
  double gg[6][3];  // G g
  for (int r = 0; r < 6; ++r)
    for (int j = 0; j < 3; ++j) gg[r][j] = kG[r][0] * g[j] + kG[r][1] * g[3 + j] + kG[r][2] * g[6 + j];
  for (int r = 0; r < 6; ++r)
    for (int q = 0; q < 6; ++q) {
      u[6 * r + q] = static_cast<float>(gg[r][0] * kG[q][0] + gg[r][1] * kG[q][1] + gg[r][2] * kG[q][2]);
    }
}

}  // namespace omni::kernels::gemm
// The vector transforms, for the per-ISA files only (they define OMNI_SIMD_BODY): templates
// over a simd/vec.h struct V, written with Vec's operators and simd::Shuffles<V>.
#if defined(OMNI_SIMD_BODY)
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {
namespace winograd_detail {

#define OMNI_WINO_INLINE __attribute__((always_inline)) inline

// One 1-D B^T d over six vectors, in place.
template <class Vec> OMNI_WINO_INLINE void input_1d(Vec* d) {
  const Vec a = d[4] - 4.0f * d[2], b = d[3] - 4.0f * d[1];
  const Vec c = d[4] - d[2], e = 2.0f * (d[3] - d[1]);
  const Vec r0 = 4.0f * d[0] - 5.0f * d[2] + d[4];
  const Vec r5 = 4.0f * d[1] - 5.0f * d[3] + d[5];
  d[0] = r0, d[1] = a + b, d[2] = a - b, d[3] = c + e, d[4] = c - e, d[5] = r5;
}

// One 1-D A^T m: six vectors in, four out.
template <class Vec> OMNI_WINO_INLINE void output_1d(const Vec* m, Vec* y) {
  const Vec s12 = m[1] + m[2], d12 = m[1] - m[2], s34 = m[3] + m[4], d34 = m[3] - m[4];
  y[0] = m[0] + s12 + s34;
  y[1] = d12 + 2.0f * d34;
  y[2] = s12 + 4.0f * s34;
  y[3] = d12 + 8.0f * d34 + m[5];
}

inline size_t clamp_lanes(int64_t x, int lanes) {
  return static_cast<size_t>(std::min<int64_t>(std::max<int64_t>(x, 0), lanes));
}

// Row a of the windows: the 4n + 2 inputs from x0 as five vectors (masked loads do the
// padding), split by column mod 4 (two rounds of even / odd), plus columns 4 and 5 of each
// window (columns 0 and 1 shifted by one tile).
template <class V>
OMNI_WINO_INLINE void load_window_row(const WinogradInputSegment& s, int64_t y, typename V::Vec* col) {
  constexpr int L = V::kLanes;
  using Vec = typename V::Vec;
  using S = simd::Shuffles<V>;
  if (y < 0 || y >= s.in_h) {
    for (int b = 0; b < 6; ++b) col[b] = V::zero();
    return;
  }
  const float* row = s.plane + y * s.in_w + s.x0;
  const int64_t first = std::max<int64_t>(0, -s.x0), end = std::min<int64_t>(s.in_w - s.x0, 4 * s.n + 2);
  Vec v[5];
  for (int k = 0; k < 5; ++k) {
    const size_t lo = clamp_lanes(first - k * L, L), hi = clamp_lanes(end - k * L, L);
    v[k] = lo < hi ? V::load_range(row + k * L, lo, hi) : V::zero();
  }
  const Vec e01 = S::evens(v[0], v[1]), o01 = S::odds(v[0], v[1]);
  const Vec e23 = S::evens(v[2], v[3]), o23 = S::odds(v[2], v[3]);
  col[0] = S::evens(e01, e23), col[2] = S::odds(e01, e23);
  col[1] = S::evens(o01, o23), col[3] = S::odds(o01, o23);
  col[4] = S::template shift_in<0>(col[0], v[4]);
  col[5] = S::template shift_in<1>(col[1], v[4]);
}

template <class V>
void input_segment(const WinogradInputSegment& s) {
  using Vec = typename V::Vec;
  // Rows first (d B, as each row is loaded), then columns: 36 vectors live between the two.
  Vec h[6][6];
  for (int a = 0; a < 6; ++a) {
    load_window_row<V>(s, s.y0 + a, h[a]);
    input_1d(h[a]);
  }
  for (int q = 0; q < 6; ++q) {
    Vec col[6];
    for (int a = 0; a < 6; ++a) col[a] = h[a][q];
    input_1d(col);
    for (int r = 0; r < 6; ++r) {
      float* dst = s.v + (6 * r + q) * s.point_stride;
      s.n == V::kLanes ? V::storeu(dst, col[r]) : V::store_partial(dst, col[r], static_cast<size_t>(s.n));
    }
  }
}

template <class V>
void output_segment(const WinogradOutputSegment& s) {
  constexpr int L = V::kLanes;
  using Vec = typename V::Vec;
  using S = simd::Shuffles<V>;
  Vec t[4][6];  // (A^T M)[i][q], a column of M at a time
  for (int q = 0; q < 6; ++q) {
    Vec col[6], y[4];
    for (int r = 0; r < 6; ++r) col[r] = V::loadu(s.m + (6 * r + q) * s.point_stride);
    output_1d(col, y);
    for (int i = 0; i < 4; ++i) t[i][q] = y[i];
  }
  const Vec zero = V::zero();
  for (int i = 0; i < s.rows; ++i) {
    Vec y[4];
    output_1d(t[i], y);
    // Tile l's column j is output column 4 l + j: interleave the four column vectors.
    const Vec a_lo = S::zip_lo(y[0], y[2]), a_hi = S::zip_hi(y[0], y[2]);
    const Vec b_lo = S::zip_lo(y[1], y[3]), b_hi = S::zip_hi(y[1], y[3]);
    const Vec out[4] = {S::zip_lo(a_lo, b_lo), S::zip_hi(a_lo, b_lo), S::zip_lo(a_hi, b_hi), S::zip_hi(a_hi, b_hi)};
    float* row = s.y + i * s.out_w;
    const float* res = s.residual ? s.residual + i * s.out_w : nullptr;
    for (int k = 0; k < 4 && k * L < s.cols; ++k) {
      const size_t n = static_cast<size_t>(std::min(L, s.cols - k * L));
      Vec x = out[k] + s.bias;
      if (res) x += n == L ? V::loadu(res + k * L) : V::load_partial(res + k * L, n);
      if (s.relu) x = V::select(V::less(x, zero), zero, x);  // NaN stays NaN, like std::max(x, 0.0f)
      n == L ? V::storeu(row + k * L, x) : V::store_partial(row + k * L, x, n);
    }
  }
}

#undef OMNI_WINO_INLINE

}  // namespace winograd_detail

// The transforms of one ISA's V.
template <class V>
constexpr WinogradF43Transforms make_winograd_f43_transforms(Isa isa) {
  return {.isa = isa,
          .lanes = V::kLanes,
          .input = winograd_detail::input_segment<V>,
          .output = winograd_detail::output_segment<V>};
}

}  // namespace
}  // namespace omni::kernels::gemm
#endif  // OMNI_SIMD_BODY
