// Reference AddRelu: Y = max(A + B, 0) with numpy broadcasting, float32.
#include <algorithm>
#include <array>

#include "omni/kernels/broadcast.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct AddReluState : KernelState {
  Broadcast<2> broadcast;
};

std::unique_ptr<KernelState> prepare_add_relu(const PrepareContext& ctx) {
  ctx.require(ctx.input(0).dtype == DType::kFloat32 && ctx.input(1).dtype == DType::kFloat32, "needs float32 inputs");
  auto s = std::make_unique<AddReluState>();
  s->broadcast = Broadcast<2>({ctx.input(0).shape, ctx.input(1).shape}, ctx.output(0).shape);
  return s;
}

void run_add_relu(const RunContext& ctx) {
  const float* a = ctx.inputs[0].as<const float>();
  const float* b = ctx.inputs[1].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  ctx.state_as<AddReluState>().broadcast.run(
      [&](int64_t i, const std::array<int64_t, 2>& in) { y[i] = std::max(a[in[0]] + b[in[1]], 0.0f); });
}

}  // namespace

OMNI_REGISTER_KERNEL(add_relu_ref, {.op = "AddRelu", .name = "ref", .prepare = prepare_add_relu, .run = run_add_relu});

}  // namespace omni::kernels
