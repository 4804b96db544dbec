// Gelu (ONNX opset 20's definition; made by graph/passes/fuse_gelu.cpp for older opsets):
// approximate = "none": y = 0.5 * x * (1 + erf(x / sqrt(2)));
// approximate = "tanh": y = 0.5 * x * (1 + tanh(sqrt(2 / pi) * (x + 0.044715 * x^3))).
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_gelu(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  const std::string approximate = ctx.node().attr_string("approximate", "none");
  ctx.require(approximate == "none" || approximate == "tanh",
              "approximate must be \"none\" or \"tanh\", not \"" + approximate + "\"");
  infer_same_as_input0(ctx);
}

}  // namespace

OMNI_REGISTER_OP(gelu, {.op = "Gelu", .attrs = {{"approximate", AttrType::kString, std::string("none")}}, .infer = infer_gelu});

}  // namespace omni::graph
