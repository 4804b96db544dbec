// Sliding-window arithmetic of Conv and the pooling ops: output sizes and the padding that
// auto_pad, pads, strides, dilations and ceil_mode give. The ops' shape inference and their
// kernels both call this one place, so the shapes they agree on cannot drift apart.
//
// ONNX opset-17 rules, per spatial axis (effective kernel E = (kernel - 1) * dilation + 1):
//   NOTSET      out = floor((in + pad_begin + pad_end - E) / stride) + 1   (ceil with ceil_mode;
//               a last window that would start inside the end padding is dropped, as in PyTorch
//               and in ONNX's later clarification of the spec)
//   VALID       no padding, out = floor((in - E) / stride) + 1
//   SAME_UPPER  out = ceil(in / stride), total pad = max(0, (out - 1) * stride + E - in),
//   SAME_LOWER  split evenly; the odd one goes to the end (UPPER) or the beginning (LOWER)
// ceil_mode does not change the auto_pad sizes (the spec's VALID/SAME formulas hold either way).
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph {

// One spatial axis of a sliding window: window o covers input positions
// window_start(o) + j * dilation for j in [0, kernel).
struct WindowAxis {
  int64_t input = 1;
  int64_t output = 1;
  int64_t kernel = 1;
  int64_t stride = 1;
  int64_t dilation = 1;
  int64_t pad_begin = 0;
  int64_t pad_end = 0;

  int64_t window_start(int64_t o) const { return o * stride - pad_begin; }
  // Whether `position` lies in the input or its padding (ceil_mode windows can pass both).
  bool in_padded_input(int64_t position) const { return position >= -pad_begin && position < input + pad_end; }
  // The outputs [first, second) whose tap j reads the input rather than padding; first >=
  // second means none. Kernels use it to run their inner loops without bounds checks.
  std::pair<int64_t, int64_t> outputs_reading_input(int64_t j) const {
    const int64_t offset = j * dilation - pad_begin;  // input position of tap j in window 0
    const int64_t first = offset >= 0 ? 0 : (-offset + stride - 1) / stride;
    const int64_t last = input - 1 - offset;  // o * stride may reach this
    const int64_t end = last < 0 ? 0 : last / stride + 1;
    return {std::min(first, output), std::min(end, output)};
  }
};

// Largest kernel, stride, dilation or pad we accept: keeps all window arithmetic far from
// int64 overflow (inputs are untrusted files).
inline constexpr int64_t kMaxWindowParam = (int64_t{1} << 31) - 1;

// The window geometry of `node` for a kernel of `kernel` dims over the spatial dims `input`
// (same length). Reads the node's strides, dilations, pads, auto_pad and ceil_mode attributes
// (absent ones take the ONNX defaults, so ops without e.g. ceil_mode simply get 0). Throws
// omni::Error naming the node for attribute lists of the wrong length, non-positive kernels,
// strides or dilations, negative pads, an unknown auto_pad, pads given together with auto_pad,
// or a window larger than the padded input.
std::vector<WindowAxis> window_geometry(const Node& node, const Shape& input, const std::vector<int64_t>& kernel);

// The spatial output dims of a geometry.
Shape window_output_dims(const std::vector<WindowAxis>& axes);

// Prepends unit axes (input = output = kernel = 1) up to `rank` axes, so one kernel loop over
// `rank` dims serves every lower spatial rank. Throws if there are already more axes.
std::vector<WindowAxis> pad_window_rank(std::vector<WindowAxis> axes, size_t rank);

}  // namespace omni::graph
