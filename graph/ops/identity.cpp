// Identity, and Dropout in inference: the output is the input. Dropout's optional mask output
// is all true; a training_mode input must be a constant false (we do not train).
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_dropout(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kFloat32, DType::kFloat16, DType::kBFloat16});
  if (ctx.has_input(1)) {
    ctx.require_dtype(1, {DType::kFloat32, DType::kFloat16, DType::kBFloat16});
    ctx.require(numel(ctx.input_shape(1)) == 1, "ratio must be a scalar, got shape " + to_string(ctx.input_shape(1)));
  }
  if (ctx.has_input(2)) {
    const Value& training_mode = ctx.input(2);
    ctx.require(training_mode.dtype == DType::kBool && numel(training_mode.shape) == 1 && training_mode.is_constant(),
                "training_mode must be a constant bool scalar");
    ctx.require(training_mode.constant->as<uint8_t>()[0] == 0,
                "training_mode is true: only inference (training_mode false) is supported");
  }
  ctx.set_output(0, ctx.input_dtype(0), ctx.input_shape(0));
  if (ctx.num_outputs() > 1) ctx.set_output(1, DType::kBool, ctx.input_shape(0));
}

}  // namespace

OMNI_REGISTER_OP(identity, {.op = "Identity", .infer = infer_same_as_input0});
OMNI_REGISTER_OP(dropout, {.op = "Dropout",
                           .min_inputs = 1,
                           .max_inputs = 3,
                           .min_outputs = 1,
                           .max_outputs = 2,
                           .attrs = {{"seed", AttrType::kInt}},
                           .infer = infer_dropout});

}  // namespace omni::graph
