// Reference Shape: shapes are static, so the dims are known at prepare(); run() writes them.
#include <algorithm>
#include <cstring>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct ShapeState : KernelState {
  std::vector<int64_t> dims;
};

std::unique_ptr<KernelState> prepare_shape(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const auto rank = static_cast<int64_t>(in.size());
  // The first dim taken, clamped as shape inference clamps it; the count is the output's dim.
  int64_t start = ctx.node().attr_int("start", 0);
  start = std::clamp<int64_t>(start < 0 ? start + rank : start, 0, rank);
  auto state = std::make_unique<ShapeState>();
  state->dims.assign(in.begin() + start, in.begin() + start + ctx.output(0).shape[0]);
  return state;
}

void run_shape(const RunContext& ctx) {
  const auto& dims = ctx.state_as<ShapeState>().dims;
  if (!dims.empty()) std::memcpy(ctx.outputs[0].data, dims.data(), dims.size() * sizeof(int64_t));
}

}  // namespace

OMNI_REGISTER_KERNEL(shape_ref, {.op = "Shape", .name = "ref", .prepare = prepare_shape, .run = run_shape});

}  // namespace omni::kernels
