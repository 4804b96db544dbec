// Reference Gemm: for each output row, acc[n] = sum over k of A'[m, k] * B'[k, n] (k ascending,
// float), then Y = alpha * acc + beta * C. Transposes and C's broadcast are element strides
// fixed in prepare(). Threads split the rows, which keeps results identical for any count.
//
// In int8 (kernels::int8_gemm; quantize.h), the oracle of the int8 kernels: B quantized per
// column at load, A's elements quantized with 1 / input_scale, acc the exact int32 sum of
// their products, Y = float(acc) * output_scale[n], then beta * C added: a C of [M, N] (M, N
// not 1) as fma(C, beta, Y), any other as Y + beta * C (the int8 kernels' epilogue order).
#include <algorithm>
#include <cmath>
#include <optional>

#include "omni/kernels/parallel_for.h"
#include "omni/kernels/quantize.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct GemmState : KernelState {
  int64_t m = 0, k = 0, n = 0;
  float alpha = 1.0f, beta = 1.0f;
  // A'[m, k] = A[m * a_m + k * a_k], B'[k, n] = B[k * b_k + n * b_n], C[m * c_m + n * c_n].
  int64_t a_m = 0, a_k = 0, b_k = 0, b_n = 0, c_m = 0, c_n = 0;
  bool has_c = false;
  // int8: the quantized B, int8_output_scales (alpha in them), 1 / input_scale, and whether C
  // is a whole [M, N] matrix.
  std::optional<Int8Columns> int8_b;
  std::vector<float> output_scales;
  float inv_input_scale = 1.0f;
  bool c_matrix = false;
};

std::unique_ptr<KernelState> prepare_gemm(const PrepareContext& ctx) {
  auto s = std::make_unique<GemmState>();
  const graph::Node& node = ctx.node();
  const graph::Shape& a = ctx.input(0).shape;
  const graph::Shape& b = ctx.input(1).shape;
  const bool trans_a = node.attr_int("transA", 0) != 0;
  const bool trans_b = node.attr_int("transB", 0) != 0;
  s->alpha = node.attr_float("alpha", 1.0f);
  s->beta = node.attr_float("beta", 1.0f);
  s->m = trans_a ? a[1] : a[0];
  s->k = trans_a ? a[0] : a[1];
  s->n = trans_b ? b[0] : b[1];
  s->a_m = trans_a ? 1 : a[1];
  s->a_k = trans_a ? a[1] : 1;
  s->b_k = trans_b ? 1 : b[1];
  s->b_n = trans_b ? b[1] : 1;
  s->has_c = ctx.has_input(2);
  if (s->has_c) {
    const graph::Shape& c = ctx.input(2).shape;
    const int64_t c_rows = c.size() == 2 ? c[0] : 1;
    const int64_t c_cols = c.empty() ? 1 : c.back();
    s->c_m = c_rows == 1 ? 0 : c_cols;
    s->c_n = c_cols == 1 ? 0 : 1;
    s->c_matrix = c_rows == s->m && s->m != 1 && c_cols == s->n && s->n != 1;
  }
  if (int8_gemm(ctx)) {
    const float input_scale = node.attr_float("input_scale", 1.0f);
    s->inv_input_scale = 1.0f / input_scale;
    s->int8_b = quantize_int8_columns(ctx.input(1).constant->as<float>(), s->b_k, s->b_n, s->k, s->n);
    s->output_scales = int8_output_scales(input_scale, s->int8_b->scales, s->alpha);
  }
  return s;
}

void run_gemm_int8(const RunContext& ctx) {
  const auto& s = ctx.state_as<GemmState>();
  const float* a = ctx.inputs[0].as<const float>();
  const float* c = s.has_c ? ctx.inputs[2].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  parallel_for(ctx.threads, s.m, [&](int64_t m) {
    for (int64_t n = 0; n < s.n; ++n) {
      int32_t acc = 0;
      for (int64_t k = 0; k < s.k; ++k) {
        acc += quantize_int8(a[m * s.a_m + k * s.a_k], s.inv_input_scale) * s.int8_b->at(k, n);
      }
      float v = static_cast<float>(acc) * s.output_scales[static_cast<size_t>(n)];
      if (c) {
        const float c_mn = c[m * s.c_m + n * s.c_n];
        v = s.c_matrix ? std::fma(c_mn, s.beta, v) : v + s.beta * c_mn;
      }
      y[m * s.n + n] = v;
    }
  });
}

void run_gemm(const RunContext& ctx) {
  const auto& s = ctx.state_as<GemmState>();
  if (s.int8_b) return run_gemm_int8(ctx);
  const float* a = ctx.inputs[0].as<const float>();
  const float* b = ctx.inputs[1].as<const float>();
  const float* c = s.has_c ? ctx.inputs[2].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();

  parallel_for(ctx.threads, s.m, [&](int64_t m) {
    float* y_row = y + m * s.n;
    std::fill(y_row, y_row + s.n, 0.0f);
    for (int64_t k = 0; k < s.k; ++k) {
      const float a_mk = a[m * s.a_m + k * s.a_k];
      for (int64_t n = 0; n < s.n; ++n) y_row[n] += a_mk * b[k * s.b_k + n * s.b_n];
    }
    for (int64_t n = 0; n < s.n; ++n) {
      y_row[n] = c ? s.alpha * y_row[n] + s.beta * c[m * s.c_m + n * s.c_n] : s.alpha * y_row[n];
    }
  });
}

}  // namespace

OMNI_REGISTER_KERNEL(gemm_ref, {.op = "Gemm", .name = "ref", .prepare = prepare_gemm, .run = run_gemm});

}  // namespace omni::kernels
