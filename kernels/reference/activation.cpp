// Reference kernels for unary float activations.
#include <algorithm>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

template <float (*F)(float)>
void run_unary(const RunContext& ctx) {
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t n = ctx.outputs[0].numel;
  for (int64_t i = 0; i < n; ++i) y[i] = F(x[i]);
}

float relu(float x) { return std::max(x, 0.0f); }

}  // namespace

OMNI_REGISTER_KERNEL(relu_ref, {.op = "Relu", .name = "ref", .prepare = prepare_stateless, .run = run_unary<relu>});

}  // namespace omni::kernels
