// Identity, and Dropout as inference runs it: the output is the input, Dropout's optional mask
// output all true. A training_mode input must be a constant; true is accepted only with a
// constant ratio of 0 (what PyTorch exports from train mode with dropout 0, or with
// TrainingMode.PRESERVE), where training drops nothing either. Any other training-mode
// Dropout would drop values at random, which a deployed policy must not: refused.
#include <cstring>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// A constant scalar +0 or -0 (float32, float16 or bfloat16).
bool constant_zero(const Value& v) {
  if (!v.is_constant()) return false;
  if (v.dtype == DType::kFloat32) {
    float x;
    std::memcpy(&x, v.constant->data(), sizeof x);
    return x == 0.0f;
  }
  std::uint16_t bits;
  std::memcpy(&bits, v.constant->data(), sizeof bits);
  return (bits & 0x7fff) == 0;
}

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
    if (training_mode.constant->as<uint8_t>()[0] != 0) {
      ctx.require(ctx.has_input(1) && constant_zero(ctx.input(1)),
                  std::string("training_mode is true with ") +
                      (!ctx.has_input(1) ? "the default ratio 0.5"
                                         : ctx.input(1).is_constant() ? "a non-zero ratio" : "a ratio given at run time") +
                      ": not supported (training dropout drops values at random); only a constant ratio of 0 "
                      "(nothing dropped) converts (export in eval mode, or with dropout 0)");
    }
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
