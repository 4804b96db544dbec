#include "omni/kernels/quantize.h"

#include <algorithm>

#include "omni/kernels/kernel.h"

namespace omni::kernels {

Int8Columns quantize_int8_columns(const float* w, int64_t k_stride, int64_t n_stride, int64_t k, int64_t n) {
  Int8Columns q{.k = k, .n = n};
  q.values.resize(static_cast<size_t>(k * n));
  q.scales.resize(static_cast<size_t>(n));
  q.sums.assign(static_cast<size_t>(n), 0);
  for (int64_t col = 0; col < n; ++col) {
    float max_abs = 0.0f;
    for (int64_t row = 0; row < k; ++row) max_abs = std::max(max_abs, std::fabs(w[row * k_stride + col * n_stride]));
    const float scale = int8_scale(max_abs);
    q.scales[static_cast<size_t>(col)] = scale;
    const float inv_scale = 1.0f / scale;
    for (int64_t row = 0; row < k; ++row) {
      const int32_t v = quantize_int8(w[row * k_stride + col * n_stride], inv_scale);
      q.values[static_cast<size_t>(row * n + col)] = static_cast<int8_t>(v);
      q.sums[static_cast<size_t>(col)] += v;
    }
  }
  return q;
}

namespace {

// What both int8 forms need: Precision::kInt8, a positive finite input_scale, float32
// activations (input 0) at run time and constant float32 weights (input 1).
bool int8_operands(const PrepareContext& ctx) {
  if (ctx.precision() != Precision::kInt8 || ctx.num_inputs() < 2) return false;
  const float scale = ctx.node().attr_float("input_scale", 0.0f);
  if (!(scale > 0.0f) || !std::isfinite(scale)) return false;
  const graph::Value& x = ctx.input(0);
  const graph::Value& w = ctx.input(1);
  return !x.is_constant() && w.is_constant() && x.dtype == DType::kFloat32 && w.dtype == DType::kFloat32;
}

}  // namespace

bool int8_gemm(const PrepareContext& ctx) {
  if (ctx.node().op != "Gemm" || !int8_operands(ctx)) return false;
  const graph::Shape& a = ctx.input(0).shape;
  if (a.size() != 2 || ctx.input(1).shape.size() != 2) return false;
  return (ctx.node().attr_int("transA", 0) != 0 ? a[0] : a[1]) <= kInt8MaxDepth;
}

bool int8_conv(const PrepareContext& ctx) {
  const graph::Node& node = ctx.node();
  if ((node.op != "Conv" && node.op != "FusedConv") || !int8_operands(ctx) || node.attr_int("group", 1) != 1) {
    return false;
  }
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  return (x.size() == 3 || x.size() == 4) && graph::numel(w) / w.at(0) <= kInt8MaxDepth;
}

std::vector<float> int8_output_scales(float input_scale, const std::vector<float>& weight_scales, float alpha) {
  std::vector<float> out(weight_scales.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = alpha * (input_scale * weight_scales[i]);
  return out;
}

}  // namespace omni::kernels
