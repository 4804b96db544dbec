// ReduceSum, ReduceMean, ReduceMax in their opset-17 forms: ReduceMean/ReduceMax (opset 13)
// take `axes` as an attribute, ReduceSum (opset 13) as an optional constant input with
// noop_with_empty_axes. No axes means all axes (or none, for ReduceSum's noop); keepdims keeps
// the reduced dims as 1.
#include <algorithm>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_reduce(InferContext& ctx) {
  const Node& node = ctx.node();
  const bool is_sum = node.op == "ReduceSum";
  if (node.op == "ReduceMean") {
    ctx.require_dtype(0, {DType::kFloat32});
  } else {
    ctx.require_dtype(0, {DType::kFloat32, DType::kInt64});
  }
  const Shape& x = ctx.input_shape(0);
  const int64_t rank = static_cast<int64_t>(x.size());
  std::vector<int64_t> axes =
      is_sum ? (ctx.has_input(1) ? ctx.constant_ints(1) : std::vector<int64_t>{}) : node.attr_ints("axes");
  std::vector<bool> reduced(x.size(), false);
  if (axes.empty()) {
    const bool noop = is_sum && node.attr_int("noop_with_empty_axes", 0) != 0;
    std::fill(reduced.begin(), reduced.end(), !noop);
  }
  for (int64_t axis : axes) {
    const int64_t a = normalize_axis(axis, rank, node.label());
    ctx.require(!reduced[a], "axis " + std::to_string(axis) + " is given twice");
    reduced[a] = true;
  }
  const bool keepdims = node.attr_int("keepdims", 1) != 0;
  Shape y;
  for (size_t d = 0; d < x.size(); ++d) {
    if (!reduced[d]) {
      y.push_back(x[d]);
    } else if (keepdims) {
      y.push_back(1);
    }
  }
  ctx.set_output(0, ctx.input_dtype(0), y);
}

}  // namespace

OMNI_REGISTER_OP(reduce_sum, {.op = "ReduceSum",
                              .min_inputs = 1,
                              .max_inputs = 2,
                              .attrs = {{"keepdims", AttrType::kInt, int64_t{1}},
                                        {"noop_with_empty_axes", AttrType::kInt, int64_t{0}}},
                              .infer = infer_reduce});
OMNI_REGISTER_OP(reduce_mean, {.op = "ReduceMean",
                               .attrs = {{"axes", AttrType::kInts}, {"keepdims", AttrType::kInt, int64_t{1}}},
                               .infer = infer_reduce});
OMNI_REGISTER_OP(reduce_max, {.op = "ReduceMax",
                              .attrs = {{"axes", AttrType::kInts}, {"keepdims", AttrType::kInt, int64_t{1}}},
                              .infer = infer_reduce});

}  // namespace omni::graph
