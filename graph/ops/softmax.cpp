// Softmax (ONNX opset 13): along one axis (default -1), Y = exp(X - max) / sum(exp(X - max)).
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_softmax(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  const int64_t rank = static_cast<int64_t>(ctx.input_shape(0).size());
  ctx.require(rank >= 1, "X must have rank at least 1");
  normalize_axis(ctx.node().attr_int("axis", -1), rank, ctx.node().label());
  infer_same_as_input0(ctx);
}

}  // namespace

OMNI_REGISTER_OP(softmax, {.op = "Softmax", .attrs = {{"axis", AttrType::kInt, int64_t{-1}}}, .infer = infer_softmax});

}  // namespace omni::graph
