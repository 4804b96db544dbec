// MatMul (ONNX opset 13, numpy semantics): A [..., M, K] x B [..., K, N] -> [..., M, N], the
// batch dims broadcast; a 1-D A is [1, K] and a 1-D B is [K, 1], their unit dim dropped after.
#include <algorithm>

#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_matmul(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  ctx.require_dtype(1, {DType::kFloat32});
  const Shape& a = ctx.input_shape(0);
  const Shape& b = ctx.input_shape(1);
  ctx.require(!a.empty() && !b.empty(),
              "MatMul needs operands of rank at least 1, got A " + to_string(a) + " and B " + to_string(b));
  const int64_t k_a = a.back();
  const int64_t k_b = b.size() == 1 ? b[0] : b[b.size() - 2];
  ctx.require(k_a == k_b, "A " + to_string(a) + " and B " + to_string(b) + " disagree on the inner dim (" +
                              std::to_string(k_a) + " vs " + std::to_string(k_b) + ")");
  const Shape batch_a(a.begin(), a.end() - std::min<std::ptrdiff_t>(2, static_cast<std::ptrdiff_t>(a.size())));
  const Shape batch_b(b.begin(), b.end() - std::min<std::ptrdiff_t>(2, static_cast<std::ptrdiff_t>(b.size())));
  Shape y;
  try {
    y = broadcast_shapes(batch_a, batch_b);
  } catch (const Error& e) {
    ctx.require(false, std::string("batch dims: ") + e.what());
  }
  if (a.size() >= 2) y.push_back(a[a.size() - 2]);
  if (b.size() >= 2) y.push_back(b.back());
  ctx.set_output(0, DType::kFloat32, y);
}

}  // namespace

OMNI_REGISTER_OP(matmul, {.op = "MatMul", .min_inputs = 2, .max_inputs = 2, .infer = infer_matmul});

}  // namespace omni::graph
