// Reference Split: output k is one strided copy out of the input, starting along the axis
// after the outputs before it. The piece sizes are the outputs' inferred dims.
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct SplitState : KernelState {
  std::vector<StridedCopy> copies;  // one per output
};

std::unique_ptr<KernelState> prepare_split(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const auto axis = static_cast<size_t>(
      graph::normalize_axis(ctx.node().attr_int("axis", 0), static_cast<int64_t>(in.size()), ctx.node().label()));
  const std::vector<int64_t> in_strides = graph::strides_of(in);
  auto state = std::make_unique<SplitState>();
  int64_t start = 0;  // where output k begins along the axis
  for (size_t k = 0; k < ctx.num_outputs(); ++k) {
    const graph::Shape& out = ctx.output(k).shape;
    StridedCopy copy{
        out, in_strides, graph::strides_of(out), start * in_strides[axis], 0, dtype_size(ctx.input(0).dtype)};
    copy.simplify();
    state->copies.push_back(std::move(copy));
    start += out[axis];
  }
  return state;
}

void run_split(const RunContext& ctx) {
  const auto& copies = ctx.state_as<SplitState>().copies;
  for (size_t k = 0; k < copies.size(); ++k) copies[k].run(ctx.inputs[0].data, ctx.outputs[k].data);
}

}  // namespace

OMNI_REGISTER_KERNEL(split_ref, {.op = "Split", .name = "ref", .prepare = prepare_split, .run = run_split});

}  // namespace omni::kernels
