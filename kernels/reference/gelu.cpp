// Reference Gelu, elementwise in float, in the formula's own order (ONNX's definition).
#include <cmath>
#include <numbers>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct GeluState : KernelState {
  bool tanh_approximation = false;
};

std::unique_ptr<KernelState> prepare_gelu(const PrepareContext& ctx) {
  auto s = std::make_unique<GeluState>();
  const std::string approximate = ctx.node().attr_string("approximate", "none");
  ctx.require(approximate == "none" || approximate == "tanh", "unsupported approximate \"" + approximate + "\"");
  s->tanh_approximation = approximate == "tanh";
  return s;
}

void run_gelu(const RunContext& ctx) {
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t n = ctx.outputs[0].numel;
  constexpr float kSqrt2 = std::numbers::sqrt2_v<float>;
  constexpr float kSqrt2OverPi = std::numbers::sqrt2_v<float> * std::numbers::inv_sqrtpi_v<float>;  // sqrt(2 / pi)
  if (ctx.state_as<GeluState>().tanh_approximation) {
    for (int64_t i = 0; i < n; ++i) {
      y[i] = 0.5f * x[i] * (1.0f + std::tanh(kSqrt2OverPi * (x[i] + 0.044715f * x[i] * x[i] * x[i])));
    }
  } else {
    for (int64_t i = 0; i < n; ++i) y[i] = 0.5f * x[i] * (1.0f + std::erf(x[i] / kSqrt2));
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(gelu_ref, {.op = "Gelu", .name = "ref", .prepare = prepare_gelu, .run = run_gelu});

}  // namespace omni::kernels
