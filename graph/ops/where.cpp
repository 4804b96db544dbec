// Where(condition, X, Y): X where the bool condition holds, else Y; all three broadcast to
// one shape. X and Y share a dtype (any), which the output keeps.
#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_where(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kBool});
  ctx.require(ctx.input_dtype(1) == ctx.input_dtype(2), "X and Y must share one dtype, got " +
                                                            std::string(dtype_name(ctx.input_dtype(1))) + " and " +
                                                            std::string(dtype_name(ctx.input_dtype(2))));
  try {
    const Shape shape = broadcast_shapes(broadcast_shapes(ctx.input_shape(0), ctx.input_shape(1)), ctx.input_shape(2));
    ctx.set_output(0, ctx.input_dtype(1), shape);
  } catch (const Error& e) {
    ctx.require(false, e.what());
  }
}

}  // namespace

OMNI_REGISTER_OP(where, {.op = "Where", .min_inputs = 3, .max_inputs = 3, .infer = infer_where});

}  // namespace omni::graph
