// Index arithmetic shared by the data-movement reference kernels. Transpose, Slice, Expand,
// Concat and Split are each one or more strided copies of an n-d box of elements whose source
// and destination positions are affine in the element's index; the copies move bytes, so one
// kernel serves every dtype.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/kernel.h"

namespace omni::kernels {

// Element (i_0, ..., i_{n-1}) of the box `shape` is read at element
//   src_offset + sum_k i_k * src_strides[k]   of the source and written at element
//   dst_offset + sum_k i_k * dst_strides[k]   of the destination.
// Strides are in elements; 0 repeats a source element (broadcast), negative walks backwards
// (a reversed slice). Built once in prepare(); run() does not allocate.
struct StridedCopy {
  graph::Shape shape;
  std::vector<int64_t> src_strides;
  std::vector<int64_t> dst_strides;
  int64_t src_offset = 0;
  int64_t dst_offset = 0;
  size_t elem_bytes = 0;

  // Drops dims of extent 1 and merges neighbours that are contiguous in both the source and the
  // destination, so copying whole rows becomes one memcpy. The same elements move to the same places.
  void simplify();
  void run(const void* src, void* dst) const;
};

namespace detail {

template <size_t kBytes>
inline void copy_strided(const std::byte* src, ptrdiff_t src_step, std::byte* dst, ptrdiff_t dst_step, int64_t n) {
  for (int64_t i = 0; i < n; ++i) std::memcpy(dst + i * dst_step, src + i * src_step, kBytes);
}

// The last two dims of a transpose (the source contiguous along the outer one, strided along
// the inner one): square blocks of one cache line's elements each way, so each line read (a
// block's rows of the source) is still in L1 when the next row of the destination needs it.
template <size_t kBytes>
inline void transpose_blocks(const std::byte* src, ptrdiff_t src_outer, ptrdiff_t src_inner, std::byte* dst,
                             ptrdiff_t dst_outer, ptrdiff_t dst_inner, int64_t outer, int64_t inner) {
  constexpr int64_t kBlock = 64 / kBytes;
  for (int64_t i0 = 0; i0 < outer; i0 += kBlock) {
    for (int64_t j0 = 0; j0 < inner; j0 += kBlock) {
      for (int64_t i = i0; i < std::min(outer, i0 + kBlock); ++i) {
        copy_strided<kBytes>(src + i * src_outer + j0 * src_inner, src_inner, dst + i * dst_outer + j0 * dst_inner,
                             dst_inner, std::min(inner - j0, kBlock));
      }
    }
  }
}

// Whether dims [dim, dim + 2) are the last two of a transpose of elements transpose_blocks
// handles.
inline bool is_transpose_tail(const StridedCopy& c, size_t dim) {
  return dim + 2 == c.shape.size() && c.src_strides[dim] == 1 && c.src_strides[dim + 1] != 1 &&
         (c.elem_bytes == 1 || c.elem_bytes == 2 || c.elem_bytes == 4 || c.elem_bytes == 8);
}

inline void copy_box(const StridedCopy& c, size_t dim, const std::byte* src, std::byte* dst) {
  const int64_t extent = c.shape[dim];
  const auto eb = static_cast<ptrdiff_t>(c.elem_bytes);
  const ptrdiff_t src_step = c.src_strides[dim] * eb;
  const ptrdiff_t dst_step = c.dst_strides[dim] * eb;
  if (is_transpose_tail(c, dim)) {
    const ptrdiff_t src_inner = c.src_strides[dim + 1] * eb, dst_inner = c.dst_strides[dim + 1] * eb;
    const int64_t inner = c.shape[dim + 1];
    switch (c.elem_bytes) {
      case 1: return transpose_blocks<1>(src, src_step, src_inner, dst, dst_step, dst_inner, extent, inner);
      case 2: return transpose_blocks<2>(src, src_step, src_inner, dst, dst_step, dst_inner, extent, inner);
      case 4: return transpose_blocks<4>(src, src_step, src_inner, dst, dst_step, dst_inner, extent, inner);
      default: return transpose_blocks<8>(src, src_step, src_inner, dst, dst_step, dst_inner, extent, inner);
    }
  }
  if (dim + 1 < c.shape.size()) {
    for (int64_t i = 0; i < extent; ++i) copy_box(c, dim + 1, src + i * src_step, dst + i * dst_step);
  } else if (c.src_strides[dim] == 1 && c.dst_strides[dim] == 1) {
    std::memcpy(dst, src, static_cast<size_t>(extent) * c.elem_bytes);
  } else {
    switch (c.elem_bytes) {  // a fixed size per element: a move, not a call
      case 1: copy_strided<1>(src, src_step, dst, dst_step, extent); break;
      case 2: copy_strided<2>(src, src_step, dst, dst_step, extent); break;
      case 4: copy_strided<4>(src, src_step, dst, dst_step, extent); break;
      case 8: copy_strided<8>(src, src_step, dst, dst_step, extent); break;
      default:
        for (int64_t i = 0; i < extent; ++i) std::memcpy(dst + i * dst_step, src + i * src_step, c.elem_bytes);
    }
  }
}

}  // namespace detail

inline void StridedCopy::simplify() {
  graph::Shape merged_shape;
  std::vector<int64_t> merged_src, merged_dst;
  for (size_t k = 0; k < shape.size(); ++k) {
    if (shape[k] == 0) {  // an empty box: nothing moves
      shape = {0};
      src_strides = dst_strides = {1};
      return;
    }
    if (shape[k] == 1) continue;  // index 0 only: adds nothing to either position
    // Outer (extent m, stride A) and inner (extent n, stride B) are one dim of extent m*n and
    // stride B exactly when A == n * B, in the source and in the destination.
    if (!merged_shape.empty() && merged_src.back() == src_strides[k] * shape[k] &&
        merged_dst.back() == dst_strides[k] * shape[k]) {
      merged_shape.back() *= shape[k];
      merged_src.back() = src_strides[k];
      merged_dst.back() = dst_strides[k];
    } else {
      merged_shape.push_back(shape[k]);
      merged_src.push_back(src_strides[k]);
      merged_dst.push_back(dst_strides[k]);
    }
  }
  shape = std::move(merged_shape);
  src_strides = std::move(merged_src);
  dst_strides = std::move(merged_dst);
}

inline void StridedCopy::run(const void* src, void* dst) const {
  for (int64_t d : shape) {
    if (d == 0) return;
  }
  const auto eb = static_cast<ptrdiff_t>(elem_bytes);
  const std::byte* s = static_cast<const std::byte*>(src) + src_offset * eb;
  std::byte* t = static_cast<std::byte*>(dst) + dst_offset * eb;
  if (shape.empty()) {
    std::memcpy(t, s, elem_bytes);  // a scalar box: one element
  } else {
    detail::copy_box(*this, 0, s, t);
  }
}

// The values of constant integer input i (int64 or int32): what shape inference read through
// InferContext::constant_ints; shape inference has already checked that it is a constant.
inline std::vector<int64_t> constant_ints(const PrepareContext& ctx, size_t i) {
  const graph::Value& v = ctx.input(i);
  ctx.require(v.is_constant(), "input " + std::to_string(i) + " ('" + v.name + "') must be a constant");
  const auto n = static_cast<size_t>(graph::numel(v.shape));
  std::vector<int64_t> out(n);
  if (v.dtype == DType::kInt64) {
    if (n) std::memcpy(out.data(), v.constant->data(), n * sizeof(int64_t));
  } else {
    ctx.require(v.dtype == DType::kInt32, "input " + std::to_string(i) + " must be int64 or int32");
    for (size_t k = 0; k < n; ++k) out[k] = v.constant->as<int32_t>()[k];
  }
  return out;
}

// The kernel of ops whose output holds input 0's bytes unchanged (Reshape, Flatten, Squeeze,
// Unsqueeze, Identity, Dropout in inference).
inline void run_copy_input0(const RunContext& ctx) {
  const size_t bytes = ctx.outputs[0].bytes();
  if (bytes) std::memcpy(ctx.outputs[0].data, ctx.inputs[0].data, bytes);
}

}  // namespace omni::kernels
