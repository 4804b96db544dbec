// Reference Slice: one strided copy from the first selected element, stepping by step * the
// input stride along each sliced axis. The element counts are the output's inferred dims.
#include <algorithm>

#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct SliceState : KernelState {
  StridedCopy copy;
};

std::unique_ptr<KernelState> prepare_slice(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const graph::Shape& out = ctx.output(0).shape;
  const auto rank = static_cast<int64_t>(in.size());
  const std::vector<int64_t> starts = constant_ints(ctx, 1);
  std::vector<int64_t> axes, steps(starts.size(), 1);
  if (ctx.has_input(3)) {
    axes = constant_ints(ctx, 3);
  } else {
    for (size_t k = 0; k < starts.size(); ++k) axes.push_back(static_cast<int64_t>(k));
  }
  if (ctx.has_input(4)) steps = constant_ints(ctx, 4);

  const std::vector<int64_t> in_strides = graph::strides_of(in);
  auto state = std::make_unique<SliceState>();
  StridedCopy& copy = state->copy;
  copy = {out, in_strides, graph::strides_of(out), 0, 0, dtype_size(ctx.input(0).dtype)};
  for (size_t k = 0; k < starts.size(); ++k) {
    const auto axis = static_cast<size_t>(graph::normalize_axis(axes[k], rank, ctx.node().label()));
    const int64_t dim = in[axis], step = steps[k], count = out[axis];
    if (count == 0) continue;  // nothing is read; dim may be 0
    // The first element, clamped as shape inference clamps it (ONNX's rule).
    int64_t start = starts[k] < 0 ? starts[k] + dim : starts[k];
    start = step > 0 ? std::clamp<int64_t>(start, 0, dim) : std::clamp<int64_t>(start, 0, dim - 1);
    copy.src_offset += start * in_strides[axis];
    // With count > 1, |step| < dim, so the product cannot overflow; a single element needs no stride.
    copy.src_strides[axis] = count > 1 ? step * in_strides[axis] : 0;
  }
  copy.simplify();
  return state;
}

void run_slice(const RunContext& ctx) { ctx.state_as<SliceState>().copy.run(ctx.inputs[0].data, ctx.outputs[0].data); }

}  // namespace

OMNI_REGISTER_KERNEL(slice_ref, {.op = "Slice", .name = "ref", .prepare = prepare_slice, .run = run_slice});

}  // namespace omni::kernels
