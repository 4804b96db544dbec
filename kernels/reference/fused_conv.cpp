// Reference FusedConv: Y = act(Conv(X, W, B) + R). The convolution is the reference Conv
// kernel itself (found in the registry, run on the same node: it reads only X, W, B and
// Conv's attributes), so the code base keeps one convolution loop; then one pass over Y adds
// the residual and applies the activation.
#include <algorithm>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct FusedConvState : KernelState {
  const Kernel* conv = nullptr;
  std::unique_ptr<KernelState> conv_state;
  size_t conv_inputs = 2;  // X, W and B's slot when present
  bool has_residual = false;
  bool relu = false;
};

std::unique_ptr<KernelState> prepare_fused_conv(const PrepareContext& ctx) {
  auto s = std::make_unique<FusedConvState>();
  s->conv = KernelRegistry::global().reference("Conv");
  ctx.require(s->conv != nullptr, "needs the reference Conv kernel");
  s->conv_state = s->conv->prepare(ctx);
  s->scratch_bytes = s->conv_state->scratch_bytes;
  s->conv_inputs = std::min<size_t>(ctx.num_inputs(), 3);
  s->has_residual = ctx.has_input(3);
  const std::string activation = ctx.node().attr_string("activation", "");
  ctx.require(activation.empty() || activation == "Relu", "unsupported activation \"" + activation + "\"");
  s->relu = activation == "Relu";
  return s;
}

void run_fused_conv(const RunContext& ctx) {
  const auto& s = ctx.state_as<FusedConvState>();
  const RunContext conv_ctx{ctx.inputs.first(s.conv_inputs), ctx.outputs, s.conv_state.get(), ctx.scratch, ctx.threads};
  s.conv->run(conv_ctx);
  float* y = ctx.outputs[0].as<float>();
  const int64_t n = ctx.outputs[0].numel;
  if (s.has_residual) {
    const float* r = ctx.inputs[3].as<const float>();
    for (int64_t i = 0; i < n; ++i) y[i] += r[i];
  }
  if (s.relu) {
    for (int64_t i = 0; i < n; ++i) y[i] = std::max(y[i], 0.0f);
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(fused_conv_ref, {.op = "FusedConv", .name = "ref", .prepare = prepare_fused_conv, .run = run_fused_conv});

}  // namespace omni::kernels
