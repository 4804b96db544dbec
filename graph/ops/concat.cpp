// Concat: inputs of one dtype and rank, equal in every dim but `axis`, joined along it.
#include <limits>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_concat(InferContext& ctx) {
  const Shape& first = ctx.input_shape(0);
  const auto rank = static_cast<int64_t>(first.size());
  const auto axis = static_cast<size_t>(normalize_axis(ctx.node().attr_int("axis", 0), rank, ctx.node().label()));
  Shape out = first;
  out[axis] = 0;
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    const Shape& s = ctx.input_shape(i);
    ctx.require(ctx.input_dtype(i) == ctx.input_dtype(0),
                "input " + std::to_string(i) + " has dtype " + std::string(dtype_name(ctx.input_dtype(i))) +
                    ", input 0 has " + std::string(dtype_name(ctx.input_dtype(0))));
    ctx.require(s.size() == first.size(), "input " + std::to_string(i) + " has rank " + std::to_string(s.size()) +
                                              ", input 0 has rank " + std::to_string(first.size()));
    for (size_t d = 0; d < s.size(); ++d) {
      ctx.require(d == axis || s[d] == first[d], "input " + std::to_string(i) + " " + to_string(s) +
                                                     " differs from input 0 " + to_string(first) + " outside axis " +
                                                     std::to_string(axis));
    }
    ctx.require(s[axis] >= 0 && s[axis] <= kMaxElements - out[axis], "the concatenated axis is too long");
    out[axis] += s[axis];
  }
  ctx.set_output(0, ctx.input_dtype(0), out);
}

}  // namespace

OMNI_REGISTER_OP(concat, {.op = "Concat",
                          .min_inputs = 1,
                          .max_inputs = std::numeric_limits<int>::max(),
                          .attrs = {{"axis", AttrType::kInt, std::nullopt, /*required=*/true}},
                          .infer = infer_concat});

}  // namespace omni::graph
