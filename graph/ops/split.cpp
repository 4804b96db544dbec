// Split (opset 13-17): cuts the input along `axis` into one piece per output, sized by the
// optional constant `split` input, else equal (the dim must divide evenly).
#include <limits>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_split(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const auto axis = static_cast<size_t>(
      normalize_axis(ctx.node().attr_int("axis", 0), static_cast<int64_t>(in.size()), ctx.node().label()));
  const auto pieces = static_cast<int64_t>(ctx.num_outputs());
  std::vector<int64_t> sizes;
  if (ctx.has_input(1)) {
    ctx.require(ctx.input_shape(1).size() == 1,
                "split must be a 1-D tensor, got shape " + to_string(ctx.input_shape(1)));
    sizes = ctx.constant_ints(1);
    ctx.require(static_cast<int64_t>(sizes.size()) == pieces, "split " + to_string(sizes) + " has " +
                                                                  std::to_string(sizes.size()) + " entries for " +
                                                                  std::to_string(pieces) + " outputs");
    int64_t total = 0;
    for (int64_t s : sizes) {
      ctx.require(s >= 0 && s <= in[axis] - total, "split " + to_string(sizes) + " does not sum to dim " +
                                                       std::to_string(in[axis]) + " of axis " + std::to_string(axis));
      total += s;
    }
    ctx.require(total == in[axis], "split " + to_string(sizes) + " does not sum to dim " + std::to_string(in[axis]) +
                                       " of axis " + std::to_string(axis));
  } else {
    ctx.require(in[axis] % pieces == 0, "dim " + std::to_string(in[axis]) + " of axis " + std::to_string(axis) +
                                            " does not split into " + std::to_string(pieces) +
                                            " equal parts (give the split input)");
    sizes.assign(static_cast<size_t>(pieces), in[axis] / pieces);
  }
  for (size_t k = 0; k < sizes.size(); ++k) {
    Shape out = in;
    out[axis] = sizes[k];
    ctx.set_output(k, ctx.input_dtype(0), out);
  }
}

}  // namespace

OMNI_REGISTER_OP(split, {.op = "Split",
                         .min_inputs = 1,
                         .max_inputs = 2,
                         .min_outputs = 1,
                         .max_outputs = std::numeric_limits<int>::max(),
                         .attrs = {{"axis", AttrType::kInt, int64_t{0}}},
                         .infer = infer_split});

}  // namespace omni::graph
