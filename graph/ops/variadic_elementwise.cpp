// Variadic elementwise ops (1..N inputs of one dtype) with numpy broadcasting.
#include <limits>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

constexpr int kUnbounded = std::numeric_limits<int>::max();

// Sum, Mean: float types only in ONNX.
void infer_float_variadic(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32});
  infer_broadcast(ctx);
}

// Min, Max: every numeric type in ONNX; ours are float32, float16, bfloat16, int64, int32,
// int8, uint8.
void infer_numeric_variadic(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kFloat16, DType::kBFloat16, DType::kInt64, DType::kInt32, DType::kInt8,
                        DType::kUInt8});
  infer_broadcast(ctx);
}

}  // namespace

OMNI_REGISTER_OP(sum, {.op = "Sum", .min_inputs = 1, .max_inputs = kUnbounded, .infer = infer_float_variadic});
OMNI_REGISTER_OP(mean, {.op = "Mean", .min_inputs = 1, .max_inputs = kUnbounded, .infer = infer_float_variadic});
OMNI_REGISTER_OP(min, {.op = "Min", .min_inputs = 1, .max_inputs = kUnbounded, .infer = infer_numeric_variadic});
OMNI_REGISTER_OP(max, {.op = "Max", .min_inputs = 1, .max_inputs = kUnbounded, .infer = infer_numeric_variadic});

}  // namespace omni::graph
