// Expand: broadcasts the input against the constant `shape` input, both ways (numpy rules),
// so a 1 in `shape` keeps the input's dim.
#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_expand(InferContext& ctx) {
  ctx.require(ctx.input_shape(1).size() == 1, "shape must be a 1-D tensor, got shape " + to_string(ctx.input_shape(1)));
  const std::vector<int64_t> shape = ctx.constant_ints(1);
  for (int64_t d : shape) ctx.require(d >= 0, "shape " + to_string(shape) + " has a negative dim");
  try {
    ctx.set_output(0, ctx.input_dtype(0), broadcast_shapes(ctx.input_shape(0), shape));
  } catch (const Error& e) {
    ctx.require(false, e.what());
  }
}

}  // namespace

OMNI_REGISTER_OP(expand, {.op = "Expand", .min_inputs = 2, .max_inputs = 2, .infer = infer_expand});

}  // namespace omni::graph
