// Transpose: output dim i is input dim perm[i]; perm defaults to reversing the dims.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_transpose(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const auto rank = static_cast<int64_t>(in.size());
  std::vector<int64_t> perm;
  if (ctx.node().find_attr("perm")) {
    perm = ctx.node().attr_ints("perm");
  } else {
    for (int64_t i = rank - 1; i >= 0; --i) perm.push_back(i);
  }
  ctx.require(static_cast<int64_t>(perm.size()) == rank, "perm " + to_string(perm) + " has " +
                                                             std::to_string(perm.size()) +
                                                             " entries for an input of rank " + std::to_string(rank));
  std::vector<bool> used(in.size(), false);
  Shape out(in.size());
  for (size_t i = 0; i < perm.size(); ++i) {
    const int64_t p = perm[i];
    ctx.require(p >= 0 && p < rank && !used[static_cast<size_t>(p)],
                "perm " + to_string(perm) + " is not a permutation of 0.." + std::to_string(rank - 1));
    used[static_cast<size_t>(p)] = true;
    out[i] = in[static_cast<size_t>(p)];
  }
  ctx.set_output(0, ctx.input_dtype(0), out);
}

}  // namespace

OMNI_REGISTER_OP(transpose, {.op = "Transpose", .attrs = {{"perm", AttrType::kInts}}, .infer = infer_transpose});

}  // namespace omni::graph
