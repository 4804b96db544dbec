// Reference Expand: one strided copy whose source stride is 0 along every broadcast dim.
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct ExpandState : KernelState {
  StridedCopy copy;
};

std::unique_ptr<KernelState> prepare_expand(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const graph::Shape& out = ctx.output(0).shape;
  const std::vector<int64_t> in_strides = graph::strides_of(in);
  auto state = std::make_unique<ExpandState>();
  StridedCopy& copy = state->copy;
  copy = {out, std::vector<int64_t>(out.size(), 0), graph::strides_of(out), 0, 0, dtype_size(ctx.input(0).dtype)};
  // The input's dims align with the output's last ones; a dim of 1 repeats (stride 0).
  const size_t lead = out.size() - in.size();
  for (size_t d = 0; d < in.size(); ++d) {
    if (in[d] != 1) copy.src_strides[lead + d] = in_strides[d];
  }
  copy.simplify();
  return state;
}

void run_expand(const RunContext& ctx) {
  ctx.state_as<ExpandState>().copy.run(ctx.inputs[0].data, ctx.outputs[0].data);
}

}  // namespace

OMNI_REGISTER_KERNEL(expand_ref, {.op = "Expand", .name = "ref", .prepare = prepare_expand, .run = run_expand});

}  // namespace omni::kernels
