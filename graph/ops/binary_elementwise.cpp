// Binary elementwise ops with numpy (multidirectional) broadcasting.
#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// Add, Sub, Mul, Div: both inputs of one dtype, which the output keeps.
void infer_arithmetic(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kInt64, DType::kInt32, DType::kInt8, DType::kUInt8});
  infer_broadcast(ctx);
}

// Pow's exponent may have another dtype than its base (opset 15: T1); the output is the base's
// (T: int32, int64 or a float type; ours float32).
void infer_pow(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kInt64, DType::kInt32});
  ctx.require_dtype(1, {DType::kFloat32, DType::kInt64, DType::kInt32, DType::kInt8, DType::kUInt8});
  try {
    ctx.set_output(0, ctx.input_dtype(0), broadcast_shapes(ctx.input_shape(0), ctx.input_shape(1)));
  } catch (const Error& e) {
    ctx.require(false, e.what());
  }
}

void infer_equal(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kInt64, DType::kInt32, DType::kBool});
  infer_broadcast(ctx);
  ctx.set_output(0, DType::kBool, ctx.outputs()[0].second);
}

}  // namespace

OMNI_REGISTER_OP(add, {.op = "Add", .min_inputs = 2, .max_inputs = 2, .infer = infer_arithmetic});
OMNI_REGISTER_OP(sub, {.op = "Sub", .min_inputs = 2, .max_inputs = 2, .infer = infer_arithmetic});
OMNI_REGISTER_OP(mul, {.op = "Mul", .min_inputs = 2, .max_inputs = 2, .infer = infer_arithmetic});
OMNI_REGISTER_OP(div, {.op = "Div", .min_inputs = 2, .max_inputs = 2, .infer = infer_arithmetic});
OMNI_REGISTER_OP(pow, {.op = "Pow", .min_inputs = 2, .max_inputs = 2, .infer = infer_pow});
OMNI_REGISTER_OP(equal, {.op = "Equal", .min_inputs = 2, .max_inputs = 2, .infer = infer_equal});

}  // namespace omni::graph
