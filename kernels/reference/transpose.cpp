// Reference Transpose: one strided copy that reads output dim i along input dim perm[i].
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct TransposeState : KernelState {
  StridedCopy copy;
};

std::unique_ptr<KernelState> prepare_transpose(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const auto rank = static_cast<int64_t>(in.size());
  // Shape inference has checked perm; absent, it reverses the dims.
  std::vector<int64_t> perm = ctx.node().attr_ints("perm");
  if (!ctx.node().find_attr("perm")) {
    for (int64_t i = rank - 1; i >= 0; --i) perm.push_back(i);
  }
  const std::vector<int64_t> in_strides = graph::strides_of(in);
  auto state = std::make_unique<TransposeState>();
  StridedCopy& copy = state->copy;
  copy.shape = ctx.output(0).shape;
  copy.dst_strides = graph::strides_of(copy.shape);
  for (int64_t p : perm) copy.src_strides.push_back(in_strides[static_cast<size_t>(p)]);
  copy.elem_bytes = dtype_size(ctx.input(0).dtype);
  copy.simplify();
  return state;
}

void run_transpose(const RunContext& ctx) {
  ctx.state_as<TransposeState>().copy.run(ctx.inputs[0].data, ctx.outputs[0].data);
}

}  // namespace

OMNI_REGISTER_KERNEL(transpose_ref,
                     {.op = "Transpose", .name = "ref", .prepare = prepare_transpose, .run = run_transpose});

}  // namespace omni::kernels
