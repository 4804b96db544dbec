// Gather: out = data[:axis] + indices.shape + data[axis+1:], taking data's slices at the
// indices along `axis` (negative indices count from the back). Constant indices are checked
// here; runtime indices are checked by the kernel (an out-of-range one gives a zero slice).
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_gather(InferContext& ctx) {
  const Shape& data = ctx.input_shape(0);
  const Shape& indices = ctx.input_shape(1);
  ctx.require_dtype(1, {DType::kInt64, DType::kInt32});
  const auto axis = static_cast<size_t>(
      normalize_axis(ctx.node().attr_int("axis", 0), static_cast<int64_t>(data.size()), ctx.node().label()));
  const int64_t dim = data[axis];
  if (ctx.input(1).is_constant()) {
    for (int64_t index : ctx.constant_ints(1)) {
      ctx.require(index >= -dim && index < dim, "index " + std::to_string(index) + " is out of range for dim " +
                                                    std::to_string(dim) + " of axis " + std::to_string(axis));
    }
  }
  Shape out(data.begin(), data.begin() + static_cast<int64_t>(axis));
  out.insert(out.end(), indices.begin(), indices.end());
  out.insert(out.end(), data.begin() + static_cast<int64_t>(axis) + 1, data.end());
  ctx.set_output(0, ctx.input_dtype(0), out);
}

}  // namespace

OMNI_REGISTER_OP(gather, {.op = "Gather",
                          .min_inputs = 2,
                          .max_inputs = 2,
                          .attrs = {{"axis", AttrType::kInt, int64_t{0}}},
                          .infer = infer_gather});

}  // namespace omni::graph
