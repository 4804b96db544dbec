// Cast(input, to): converts the elements to the dtype named by `to`, an ONNX
// TensorProto.DataType code (the IR keeps ONNX's codes, not our DType numbering).
#include <optional>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// The ONNX codes we cast between; others (DOUBLE = 11, STRING = 8, UINT16 = 4, ...) are rejected.
std::optional<DType> dtype_from_onnx_code(int64_t code) {
  switch (code) {
    case 1: return DType::kFloat32;
    case 2: return DType::kUInt8;
    case 3: return DType::kInt8;
    case 6: return DType::kInt32;
    case 7: return DType::kInt64;
    case 9: return DType::kBool;
    case 10: return DType::kFloat16;
    case 16: return DType::kBFloat16;
    default: return std::nullopt;
  }
}

void infer_cast(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kFloat16, DType::kBFloat16, DType::kUInt8, DType::kInt8, DType::kInt32,
                        DType::kInt64, DType::kBool});
  const int64_t code = ctx.node().attr_int("to", 0);
  const std::optional<DType> to = dtype_from_onnx_code(code);
  ctx.require(to.has_value(), "attribute 'to' = " + std::to_string(code) +
                                  " is not a supported ONNX data type (supported: 1 FLOAT, 2 UINT8, 3 INT8, "
                                  "6 INT32, 7 INT64, 9 BOOL, 10 FLOAT16, 16 BFLOAT16)");
  ctx.set_output(0, *to, ctx.input_shape(0));
}

}  // namespace

OMNI_REGISTER_OP(cast, {.op = "Cast", .attrs = {{"to", AttrType::kInt, std::nullopt, true}}, .infer = infer_cast});

}  // namespace omni::graph
