// Slice (opset 13): per listed axis, elements start, start+step, ... before end. starts/ends
// count from the back when negative and are clamped to the dim (ends of INT64_MAX/INT64_MIN,
// as PyTorch exports "to the end", are fine); axes default to 0..n-1, steps to 1.
#include <algorithm>
#include <limits>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// How many elements a slice takes from a dim, with ONNX's clamping.
int64_t slice_count(int64_t start, int64_t end, int64_t step, int64_t dim) {
  if (dim == 0) return 0;       // the clamp ranges below would be empty
  if (start < 0) start += dim;  // no overflow: start < 0 <= dim
  if (end < 0) end += dim;
  if (step > 0) {
    start = std::clamp<int64_t>(start, 0, dim);
    end = std::clamp<int64_t>(end, 0, dim);
    return end > start ? 1 + (end - start - 1) / step : 0;
  }
  start = std::clamp<int64_t>(start, 0, dim - 1);
  end = std::clamp<int64_t>(end, -1, dim - 1);
  const int64_t magnitude = step == std::numeric_limits<int64_t>::min() ? std::numeric_limits<int64_t>::max() : -step;
  return start > end ? 1 + (start - end - 1) / magnitude : 0;
}

void infer_slice(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const auto rank = static_cast<int64_t>(in.size());
  const char* names[] = {"data", "starts", "ends", "axes", "steps"};
  for (size_t i = 1; i < ctx.num_inputs(); ++i) {
    if (!ctx.has_input(i)) continue;
    ctx.require(ctx.input_shape(i).size() == 1,
                std::string(names[i]) + " must be a 1-D tensor, got shape " + to_string(ctx.input_shape(i)));
  }
  const std::vector<int64_t> starts = ctx.constant_ints(1);
  const std::vector<int64_t> ends = ctx.constant_ints(2);
  std::vector<int64_t> axes, steps(starts.size(), 1);
  if (ctx.has_input(3)) {
    axes = ctx.constant_ints(3);
  } else {
    for (size_t k = 0; k < starts.size(); ++k) axes.push_back(static_cast<int64_t>(k));
  }
  if (ctx.has_input(4)) steps = ctx.constant_ints(4);
  ctx.require(ends.size() == starts.size() && axes.size() == starts.size() && steps.size() == starts.size(),
              "starts, ends, axes and steps must have one length, got " + std::to_string(starts.size()) + ", " +
                  std::to_string(ends.size()) + ", " + std::to_string(axes.size()) + ", " +
                  std::to_string(steps.size()));
  Shape out = in;
  std::vector<bool> seen(in.size(), false);
  for (size_t k = 0; k < starts.size(); ++k) {
    const auto axis = static_cast<size_t>(normalize_axis(axes[k], rank, ctx.node().label() + ": axes"));
    ctx.require(!seen[axis], "axes " + to_string(axes) + " repeat axis " + std::to_string(axis));
    seen[axis] = true;
    ctx.require(steps[k] != 0, "steps " + to_string(steps) + " has a 0");
    out[axis] = slice_count(starts[k], ends[k], steps[k], in[axis]);
  }
  ctx.set_output(0, ctx.input_dtype(0), out);
}

}  // namespace

OMNI_REGISTER_OP(slice, {.op = "Slice", .min_inputs = 3, .max_inputs = 5, .infer = infer_slice});

}  // namespace omni::graph
