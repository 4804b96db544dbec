// AddRelu (ours, made by graph/passes/fuse_add_relu.cpp): Y = max(A + B, 0) with numpy
// broadcasting, float32.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_add_relu(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  infer_broadcast(ctx);
}

}  // namespace

OMNI_REGISTER_OP(add_relu, {.op = "AddRelu", .min_inputs = 2, .max_inputs = 2, .infer = infer_add_relu});

}  // namespace omni::graph
