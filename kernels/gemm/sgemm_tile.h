// The body of every SGEMM micro-kernel, written once over the vector-ops structs V of
// simd/vec.h (each ISA file instantiates it under its own -m flags): zero, load, loadu,
// storeu, load_partial, store_partial, broadcast, fma, add, mul, max, and kLaneFma /
// fma_lane where the ISA multiplies by a lane directly (NEON).
// The tile is MR rows x NV vectors; every loop is unrolled at compile time so the
// accumulators live in registers. What one k step multiplies is the operand policy O: V itself
// for float32 (O::load, O::broadcast, O::fma on floats), or one of simd/vec.h's bf16 pair
// policies (a word holds the pair of a k step; O::fma adds both products to the float sums),
// or an int8 quad policy (O::kIntegerSums: O::fma adds the four products of a step to int32
// sums kept in the float vectors' bits, and O::dequantize makes them floats before the
// epilogue).
// Include only from kernels/x86/ and kernels/arm/.
#pragma once

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <utility>

#include "sgemm.h"

namespace omni::kernels::gemm::detail {

// On every unrolling lambda too: GCC (for aarch64 at least) otherwise outlines some of them,
// and the accumulators then live in memory.
#define OMNI_TILE_INLINE __attribute__((always_inline))

template <int N, class F>
__attribute__((always_inline)) inline void static_for(F&& f) {
  [&]<int... I>(std::integer_sequence<int, I...>) OMNI_TILE_INLINE {
    (f(std::integral_constant<int, I>{}), ...);
  }(std::make_integer_sequence<int, N>{});
}

// C_out = [C_in +] a * b over kc for one whole MR x NR tile (rows of C_in, C_out at
// ld_in, ld_out; C_in is read if args.accumulate), fetching args.prefetch_lines lines into
// L2 on the way, one per k. Every loop is unrolled at compile time and the accumulators stay in
// registers from the first load to the last store.
template <class V, int MR, int NV, class O>
__attribute__((always_inline)) inline void accumulate_tile(size_t kc, const float* __restrict a,
                                                           const float* __restrict b, const float* c_in, size_t ld_in,
                                                           float* c_out, size_t ld_out, const SgemmTileArgs& args) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  constexpr int NR = NV * L;
  Vec acc[MR][NV];
  if (args.accumulate) {
    static_for<MR>([&](auto r) OMNI_TILE_INLINE { static_for<NV>([&](auto v) OMNI_TILE_INLINE { acc[r][v] = V::loadu(c_in + r * ld_in + v * L); }); });
  } else {
    static_for<MR>([&](auto r) OMNI_TILE_INLINE { static_for<NV>([&](auto v) OMNI_TILE_INLINE { acc[r][v] = V::zero(); }); });
  }
  for (size_t p = 0; p < kc; ++p) {
    if (p < args.prefetch_lines) __builtin_prefetch(args.prefetch + p * kFloatsPerLine, 0, 2);
    typename O::Operand bv[NV];
    static_for<NV>([&](auto v) OMNI_TILE_INLINE { bv[v] = O::load(b + v * L); });
    if constexpr (std::is_same_v<O, V> && V::kLaneFma && MR % L == 0) {
      static_for<MR / L>([&](auto q) OMNI_TILE_INLINE {
        const Vec aq = V::load(a + q * L);
        static_for<L>([&](auto l) OMNI_TILE_INLINE {
          static_for<NV>([&](auto v) OMNI_TILE_INLINE { acc[q * L + l][v] = V::template fma_lane<l>(acc[q * L + l][v], bv[v], aq); });
        });
      });
    } else {
      static_for<MR>([&](auto r) OMNI_TILE_INLINE {
        const typename O::Operand ar = O::broadcast(a + r);
        static_for<NV>([&](auto v) OMNI_TILE_INLINE { acc[r][v] = O::fma(ar, bv[v], acc[r][v]); });
      });
    }
    a += MR;
    b += NR;
  }
  static_for<MR>([&](auto r) OMNI_TILE_INLINE { static_for<NV>([&](auto v) OMNI_TILE_INLINE { V::storeu(c_out + r * ld_out + v * L, acc[r][v]); }); });
}

// Copies the top-left rows x cols of a tile between C and a dense MR x NR buffer, through
// masked loads and stores on the last vector of each row.
template <class V, int MR, int NV, bool kToC>
inline void copy_tile(float* tile, float* c, size_t ldc, size_t rows, size_t cols) {
  constexpr int L = V::kLanes;
  constexpr int NR = NV * L;
  for (size_t r = 0; r < rows; ++r) {
    for (size_t col = 0; col < cols; col += L) {
      const size_t n = std::min<size_t>(L, cols - col);
      float* t = tile + r * NR + col;
      float* p = c + r * ldc + col;
      if constexpr (kToC) {
        n == L ? V::storeu(p, V::load(t)) : V::store_partial(p, V::load(t), n);
      } else {
        V::storeu(t, n == L ? V::loadu(p) : V::load_partial(p, n));
      }
    }
  }
}

// The epilogue of SgemmTileArgs from a dense tile into the top-left rows x cols of C.
template <class V, int MR, int NV>
inline void finish_tile(const float* tile, float* c, size_t ldc, size_t rows, size_t cols, const SgemmTileArgs& args) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  constexpr int NR = NV * L;
  auto load = [&](const float* p, size_t n) { return n == L ? V::loadu(p) : V::load_partial(p, n); };
  const Vec zero = V::zero();
  const Vec residual_scale = V::broadcast(&args.residual_scale);
  for (size_t r = 0; r < rows; ++r) {
    const Vec scale = args.row_scale ? V::broadcast(args.row_scale + r) : zero;
    const Vec shift = args.row_shift ? V::broadcast(args.row_shift + r) : zero;
    for (size_t col = 0; col < cols; col += L) {
      const size_t n = std::min<size_t>(L, cols - col);
      Vec x = V::load(tile + r * NR + col);
      if (args.row_scale) {
        x = args.row_shift ? V::fma(x, scale, shift) : V::mul(x, scale);
      } else if (args.row_shift) {
        x = V::add(x, shift);
      }
      if (args.col_shift) x = V::add(x, load(args.col_shift + col, n));
      if (args.residual) x = V::fma(load(args.residual + r * args.ld_residual + col, n), residual_scale, x);
      if (args.relu) x = V::max(zero, x);  // max(0, NaN) keeps the NaN, like std::max(NaN, 0)
      n == L ? V::storeu(c + r * ldc + col, x) : V::store_partial(c + r * ldc + col, x, n);
    }
  }
}

// One micro-kernel call (see SgemmMicroKernel): rows <= MR and cols <= NR are the valid part
// of the tile. Packed panels are zero-padded, so the arithmetic is always the whole tile's,
// identical for every element; a partial tile goes through a dense copy, and so does the last
// K block of every tile, whose epilogue then reads only the valid part of its operands.
template <class V, int MR, int NV, class O = V>
__attribute__((always_inline)) inline void sgemm_tile(size_t kc, const float* a, const float* b, float* c, size_t ldc,
                                                      size_t rows, size_t cols, const SgemmTileArgs& args) {
  constexpr int NR = NV * V::kLanes;
  const bool full = rows == MR && cols == NR;
  if (full && !args.finish) return accumulate_tile<V, MR, NV, O>(kc, a, b, c, ldc, c, ldc, args);
  alignas(64) float tile[MR * NR];
  if (full) {
    accumulate_tile<V, MR, NV, O>(kc, a, b, c, ldc, tile, NR, args);
  } else {
    if (args.accumulate) copy_tile<V, MR, NV, false>(tile, c, ldc, rows, cols);
    accumulate_tile<V, MR, NV, O>(kc, a, b, tile, NR, tile, NR, args);
  }
  if (args.finish) {
    if constexpr (requires { O::kIntegerSums; }) {
      O::dequantize(tile, NR, rows, cols, args.row_offset, args.col_offset, args.col_scale);
    }
    finish_tile<V, MR, NV>(tile, c, ldc, rows, cols, args);
  } else {
    copy_tile<V, MR, NV, true>(tile, c, ldc, rows, cols);
  }
}

#undef OMNI_TILE_INLINE

}  // namespace omni::kernels::gemm::detail
