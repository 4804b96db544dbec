// Unary float activations: the output has the input's dtype and shape.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_float_unary(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  infer_same_as_input0(ctx);
}

}  // namespace

OMNI_REGISTER_OP(relu, {.op = "Relu", .infer = infer_float_unary});

}  // namespace omni::graph
