// Reference Concat: input i is one strided copy into the output, shifted along the axis by
// the dims of the inputs before it.
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct ConcatState : KernelState {
  std::vector<StridedCopy> copies;  // one per input
};

std::unique_ptr<KernelState> prepare_concat(const PrepareContext& ctx) {
  const graph::Shape& out = ctx.output(0).shape;
  const auto axis = static_cast<size_t>(
      graph::normalize_axis(ctx.node().attr_int("axis", 0), static_cast<int64_t>(out.size()), ctx.node().label()));
  const std::vector<int64_t> out_strides = graph::strides_of(out);
  auto state = std::make_unique<ConcatState>();
  int64_t start = 0;  // where input i begins along the axis
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    const graph::Shape& in = ctx.input(i).shape;
    StridedCopy copy{in, graph::strides_of(in),     out_strides,
                     0,  start * out_strides[axis], dtype_size(ctx.input(i).dtype)};
    copy.simplify();
    state->copies.push_back(std::move(copy));
    start += in[axis];
  }
  return state;
}

void run_concat(const RunContext& ctx) {
  const auto& copies = ctx.state_as<ConcatState>().copies;
  for (size_t i = 0; i < copies.size(); ++i) copies[i].run(ctx.inputs[i].data, ctx.outputs[0].data);
}

}  // namespace

OMNI_REGISTER_KERNEL(concat_ref, {.op = "Concat", .name = "ref", .prepare = prepare_concat, .run = run_concat});

}  // namespace omni::kernels
