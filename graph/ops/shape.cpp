// Shape (opset 15): the input's dims start..end-1 as a 1-D int64 tensor; start/end count from
// the back when negative and are clamped to [0, rank].
#include <algorithm>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_shape(InferContext& ctx) {
  const auto rank = static_cast<int64_t>(ctx.input_shape(0).size());
  auto clamp_to_rank = [rank](int64_t i) { return std::clamp<int64_t>(i < 0 ? i + rank : i, 0, rank); };
  const int64_t start = clamp_to_rank(ctx.node().attr_int("start", 0));
  const int64_t end = clamp_to_rank(ctx.node().attr_int("end", rank));
  ctx.set_output(0, DType::kInt64, {std::max<int64_t>(0, end - start)});
}

}  // namespace

OMNI_REGISTER_OP(shape, {.op = "Shape",
                         .attrs = {{"start", AttrType::kInt, int64_t{0}}, {"end", AttrType::kInt}},
                         .infer = infer_shape});

}  // namespace omni::graph
