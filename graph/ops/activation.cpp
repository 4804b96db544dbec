// Unary activations and elementwise math: the output has the input's dtype and shape.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_float_unary(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  infer_same_as_input0(ctx);
}

void infer_neg(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kInt64, DType::kInt32});
  infer_same_as_input0(ctx);
}

// Clip's min/max are optional inputs (opset 11+) of X's dtype (every numeric type from opset
// 12; ours float32, int64, int32, int8, uint8); ours must be constant scalars of shape [] (ONNX)
// or [1] (what some exporters write), so the kernel reads them once.
void infer_clip(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kInt64, DType::kInt32, DType::kInt8, DType::kUInt8});
  for (size_t i : {size_t{1}, size_t{2}}) {
    if (!ctx.has_input(i)) continue;
    const std::string name = i == 1 ? "min" : "max";
    ctx.require(ctx.input(i).is_constant(), name + " must be a constant: our kernels read it at load");
    ctx.require(ctx.input_dtype(i) == ctx.input_dtype(0), name + " has dtype " +
                                                               std::string(dtype_name(ctx.input_dtype(i))) +
                                                               ", X has " + std::string(dtype_name(ctx.input_dtype(0))));
    ctx.require(ctx.input_shape(i).size() <= 1 && numel(ctx.input_shape(i)) == 1,
                name + " must be a scalar, got shape " + to_string(ctx.input_shape(i)));
  }
  infer_same_as_input0(ctx);
}

}  // namespace

OMNI_REGISTER_OP(relu, {.op = "Relu", .infer = infer_float_unary});
OMNI_REGISTER_OP(leaky_relu, {.op = "LeakyRelu", .attrs = {{"alpha", AttrType::kFloat, 0.01f}}, .infer = infer_float_unary});
OMNI_REGISTER_OP(sigmoid, {.op = "Sigmoid", .infer = infer_float_unary});
OMNI_REGISTER_OP(hard_sigmoid, {.op = "HardSigmoid",
                                .attrs = {{"alpha", AttrType::kFloat, 0.2f}, {"beta", AttrType::kFloat, 0.5f}},
                                .infer = infer_float_unary});
OMNI_REGISTER_OP(hard_swish, {.op = "HardSwish", .infer = infer_float_unary});
OMNI_REGISTER_OP(tanh, {.op = "Tanh", .infer = infer_float_unary});
OMNI_REGISTER_OP(erf, {.op = "Erf", .infer = infer_float_unary});
OMNI_REGISTER_OP(exp, {.op = "Exp", .infer = infer_float_unary});
OMNI_REGISTER_OP(neg, {.op = "Neg", .infer = infer_neg});
OMNI_REGISTER_OP(reciprocal, {.op = "Reciprocal", .infer = infer_float_unary});
OMNI_REGISTER_OP(sqrt, {.op = "Sqrt", .infer = infer_float_unary});
OMNI_REGISTER_OP(clip, {.op = "Clip", .min_inputs = 1, .max_inputs = 3, .infer = infer_clip});

}  // namespace omni::graph
