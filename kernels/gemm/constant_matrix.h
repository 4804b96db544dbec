// The MatrixView a kernel's prepare() packs a constant operand from: the stored bfloat16 bits
// of a constant stored so (graph::TensorData::stored_as_bf16) when a bf16 kernel packs it, so
// no float32 copy is made; else the float32 values. Both pack to the same words: a bf16
// kernel rounds floats to bfloat16, which leaves bfloat16 values as they are.
// (Not in sgemm.h: the ISA files include that, and need no graph types.)
#pragma once

#include <cstdint>

#include "omni/graph/tensor_data.h"
#include "sgemm.h"

namespace omni::kernels::gemm {

// The matrix whose element (r, c) is element first + r * row_stride + c * col_stride of `data`.
inline MatrixView constant_matrix(const graph::TensorData& data, PackedOperands operands, int64_t row_stride,
                                  int64_t col_stride, int64_t first = 0) {
  if (data.stored_as_bf16() && operands == PackedOperands::kBf16Pairs) {
    return {nullptr, row_stride, col_stride, reinterpret_cast<const uint16_t*>(data.bf16_bytes().data()) + first};
  }
  return {data.as<float>() + first, row_stride, col_stride};
}

}  // namespace omni::kernels::gemm
