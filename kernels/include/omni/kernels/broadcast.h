// Numpy broadcasting for elementwise kernels. At prepare time, Broadcast<N> records for each
// of N inputs the element stride of every output dim (0 where that input is broadcast along
// it); run() then walks the output in row-major order and hands the visitor each output
// index together with the matching index into every input:
//
//   Broadcast<2> bc({a.shape, b.shape}, y.shape);            // prepare(): once
//   bc.run([&](int64_t i, const std::array<int64_t, 2>& in) { // run(): no allocation
//     y[i] = a[in[0]] + b[in[1]];
//   });
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "omni/graph/shape.h"

namespace omni::kernels {

// The stride (in elements) of `in` along each dim of `out`, numpy-aligned (trailing dims
// match), 0 where `in` has size 1 or lacks the dim. Throws omni::Error if `in` does not
// broadcast to `out`.
std::vector<int64_t> broadcast_strides(const graph::Shape& in, const graph::Shape& out);

template <size_t N>
class Broadcast {
 public:
  Broadcast() = default;
  Broadcast(const std::array<graph::Shape, N>& inputs, const graph::Shape& output)
      : out_shape_(output), numel_(graph::numel(output)) {
    for (size_t k = 0; k < N; ++k) strides_[k] = broadcast_strides(inputs[k], output);
  }

  int64_t numel() const { return numel_; }

  // Calls visit(out_index, in_index) for every output element, in order; in_index[k] is the
  // element of input k that broadcasts to out_index.
  template <typename Visit>
  void run(Visit&& visit) const {
    if (numel_ == 0) return;
    const size_t rank = out_shape_.size();
    if (rank == 0) {
      visit(int64_t{0}, std::array<int64_t, N>{});
      return;
    }
    // Rows along the last dim; each row's start is found by splitting the row number into
    // coordinates of the outer dims (last outer dim fastest).
    const int64_t row_length = out_shape_[rank - 1];
    const int64_t rows = numel_ / row_length;
    for (int64_t row = 0; row < rows; ++row) {
      std::array<int64_t, N> row_start{};
      int64_t rest = row;
      for (size_t d = rank - 1; d-- > 0;) {
        const int64_t coordinate = rest % out_shape_[d];
        rest /= out_shape_[d];
        for (size_t k = 0; k < N; ++k) row_start[k] += coordinate * strides_[k][d];
      }
      std::array<int64_t, N> in;
      for (int64_t j = 0; j < row_length; ++j) {
        for (size_t k = 0; k < N; ++k) in[k] = row_start[k] + j * strides_[k][rank - 1];
        visit(row * row_length + j, in);
      }
    }
  }

 private:
  graph::Shape out_shape_;
  int64_t numel_ = 0;
  std::array<std::vector<int64_t>, N> strides_;
};

}  // namespace omni::kernels
