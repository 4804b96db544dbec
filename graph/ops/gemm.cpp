// Gemm (ONNX opset 13): Y = alpha * A' B' + beta * C, A' = transA ? A^T : A ([M, K]),
// B' = transB ? B^T : B ([K, N]); the optional C broadcasts unidirectionally to [M, N].
// input_scale (not ONNX's: omni-convert --precision int8 sets it) is A's calibrated int8
// scale (omni/kernels/quantize.h), read by the int8 kernels; 0, the default, is none.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_gemm(InferContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i)) ctx.require_dtype(i, {DType::kFloat32});
  }
  const Shape& a = ctx.input_shape(0);
  const Shape& b = ctx.input_shape(1);
  ctx.require(a.size() == 2 && b.size() == 2, "A " + to_string(a) + " and B " + to_string(b) + " must be matrices");
  const bool trans_a = ctx.node().attr_int("transA", 0) != 0;
  const bool trans_b = ctx.node().attr_int("transB", 0) != 0;
  const int64_t m = trans_a ? a[1] : a[0];
  const int64_t k = trans_a ? a[0] : a[1];
  const int64_t k_b = trans_b ? b[1] : b[0];
  const int64_t n = trans_b ? b[0] : b[1];
  ctx.require(k == k_b, "A " + to_string(a) + (trans_a ? " (transposed)" : "") + " and B " + to_string(b) +
                            (trans_b ? " (transposed)" : "") + " disagree on the inner dim (" + std::to_string(k) +
                            " vs " + std::to_string(k_b) + ")");
  if (ctx.has_input(2)) {
    const Shape& c = ctx.input_shape(2);
    const Shape mn = {m, n};
    bool ok = c.size() <= 2;
    for (size_t i = 0; ok && i < c.size(); ++i) {
      const int64_t target = mn[i + 2 - c.size()];
      ok = c[i] == target || c[i] == 1;
    }
    ctx.require(ok,
                "C " + to_string(c) + " does not broadcast to [" + std::to_string(m) + ", " + std::to_string(n) + "]");
  }
  ctx.set_output(0, DType::kFloat32, {m, n});
}

}  // namespace

OMNI_REGISTER_OP(gemm, {.op = "Gemm",
                        .min_inputs = 2,
                        .max_inputs = 3,
                        .attrs = {{"alpha", AttrType::kFloat, 1.0f},
                                  {"beta", AttrType::kFloat, 1.0f},
                                  {"transA", AttrType::kInt, int64_t{0}},
                                  {"transB", AttrType::kInt, int64_t{0}},
                                  {"input_scale", AttrType::kFloat, 0.0f}},
                        .infer = infer_gemm});

}  // namespace omni::graph
