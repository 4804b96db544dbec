// Reference LayerNormalization: per row of the normalized dims, mean and variance (two passes,
// in double), then Y = (X - mean) * inv_std * Scale + B in float, as ONNX's function body with
// stash_type=1 computes it. Scale/B broadcast as a suffix, so their element is j % numel.
#include <cmath>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct LayerNormState : KernelState {
  float epsilon = 1e-5f;
  int64_t rows = 0, size = 0;               // rows of `size` normalized elements
  int64_t scale_numel = 1, bias_numel = 0;  // bias_numel 0: no B
};

std::unique_ptr<KernelState> prepare_layer_norm(const PrepareContext& ctx) {
  auto s = std::make_unique<LayerNormState>();
  const graph::Shape& x = ctx.input(0).shape;
  const int64_t axis =
      graph::normalize_axis(ctx.node().attr_int("axis", -1), static_cast<int64_t>(x.size()), ctx.node().label());
  s->epsilon = ctx.node().attr_float("epsilon", 1e-5f);
  s->rows = graph::numel(graph::Shape(x.begin(), x.begin() + axis));
  s->size = graph::numel(graph::Shape(x.begin() + axis, x.end()));
  s->scale_numel = graph::numel(ctx.input(1).shape);
  s->bias_numel = ctx.has_input(2) ? graph::numel(ctx.input(2).shape) : 0;
  return s;
}

void run_layer_norm(const RunContext& ctx) {
  const auto& s = ctx.state_as<LayerNormState>();
  const float* x = ctx.inputs[0].as<const float>();
  const float* scale = ctx.inputs[1].as<const float>();
  const float* bias = s.bias_numel ? ctx.inputs[2].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  float* mean_out = ctx.outputs.size() > 1 ? ctx.outputs[1].as<float>() : nullptr;
  float* inv_std_out = ctx.outputs.size() > 2 ? ctx.outputs[2].as<float>() : nullptr;
  for (int64_t r = 0; r < s.rows; ++r) {
    const float* xr = x + r * s.size;
    float* yr = y + r * s.size;
    double sum = 0.0;
    for (int64_t j = 0; j < s.size; ++j) sum += xr[j];
    const double mean = sum / static_cast<double>(s.size);
    double squares = 0.0;
    for (int64_t j = 0; j < s.size; ++j) squares += (xr[j] - mean) * (xr[j] - mean);
    const double var = squares / static_cast<double>(s.size);
    const float mean_f = static_cast<float>(mean);
    const float inv_std = static_cast<float>(1.0 / std::sqrt(var + static_cast<double>(s.epsilon)));
    for (int64_t j = 0; j < s.size; ++j) {
      const float normalized = (xr[j] - mean_f) * inv_std * scale[j % s.scale_numel];
      yr[j] = bias ? normalized + bias[j % s.bias_numel] : normalized;
    }
    if (mean_out) mean_out[r] = mean_f;
    if (inv_std_out) inv_std_out[r] = inv_std;
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(layer_norm_ref,
                     {.op = "LayerNormalization", .name = "ref", .prepare = prepare_layer_norm, .run = run_layer_norm});

}  // namespace omni::kernels
