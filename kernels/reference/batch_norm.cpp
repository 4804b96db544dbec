// Reference BatchNormalization (inference): per channel c,
// Y = (X - mean[c]) * (scale[c] / sqrt(var[c] + epsilon)) + B[c].
#include <cmath>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct BatchNormState : KernelState {
  float epsilon = 1e-5f;
  int64_t batch = 0, channels = 0, plane = 0;  // plane: elements per (n, c)
};

std::unique_ptr<KernelState> prepare_batch_norm(const PrepareContext& ctx) {
  auto s = std::make_unique<BatchNormState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->epsilon = ctx.node().attr_float("epsilon", 1e-5f);
  s->batch = x[0];
  s->channels = x[1];
  s->plane = graph::numel(graph::Shape(x.begin() + 2, x.end()));
  return s;
}

void run_batch_norm(const RunContext& ctx) {
  const auto& s = ctx.state_as<BatchNormState>();
  const float* x = ctx.inputs[0].as<const float>();
  const float* scale = ctx.inputs[1].as<const float>();
  const float* bias = ctx.inputs[2].as<const float>();
  const float* mean = ctx.inputs[3].as<const float>();
  const float* var = ctx.inputs[4].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  for (int64_t n = 0; n < s.batch; ++n) {
    for (int64_t c = 0; c < s.channels; ++c) {
      const float gain = scale[c] / std::sqrt(var[c] + s.epsilon);
      const int64_t base = (n * s.channels + c) * s.plane;
      for (int64_t i = 0; i < s.plane; ++i) y[base + i] = (x[base + i] - mean[c]) * gain + bias[c];
    }
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(batch_norm_ref,
                     {.op = "BatchNormalization", .name = "ref", .prepare = prepare_batch_norm, .run = run_batch_norm});

}  // namespace omni::kernels
