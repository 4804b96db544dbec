// LayerNormalization (ONNX opset 17): normalizes X over dims [axis, rank) and applies Scale and
// the optional B. Optional outputs Mean and InvStdDev have X's shape with dims [axis, rank)
// set to 1. Scale and B may broadcast as a suffix of X[axis:] (e.g. [D] for [T, D]).
#include <algorithm>

#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// Whether `p`, leading 1s dropped, equals the trailing dims of `normalized`.
bool broadcasts_as_suffix(const Shape& p, const Shape& normalized) {
  const auto first = std::find_if(p.begin(), p.end(), [](int64_t d) { return d != 1; });
  const size_t n = static_cast<size_t>(p.end() - first);
  return n <= normalized.size() && std::equal(first, p.end(), normalized.end() - static_cast<std::ptrdiff_t>(n));
}

void infer_layer_norm(InferContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i)) ctx.require_dtype(i, {DType::kFloat32});
  }
  const Node& node = ctx.node();
  const int64_t stash_type = node.attr_int("stash_type", 1);
  ctx.require(stash_type == 1, "stash_type must be 1 (float32 statistics), got " + std::to_string(stash_type));
  const Shape& x = ctx.input_shape(0);
  ctx.require(!x.empty(), "X must have rank at least 1");
  const int64_t axis = normalize_axis(node.attr_int("axis", -1), static_cast<int64_t>(x.size()), node.label());
  const Shape normalized(x.begin() + axis, x.end());
  const char* names[] = {"X", "Scale", "B"};
  for (size_t i = 1; i < ctx.num_inputs(); ++i) {
    if (!ctx.has_input(i)) continue;
    ctx.require(broadcasts_as_suffix(ctx.input_shape(i), normalized),
                std::string(names[i]) + " " + to_string(ctx.input_shape(i)) +
                    " does not broadcast to the normalized dims " + to_string(normalized));
  }
  ctx.set_output(0, DType::kFloat32, x);
  Shape stats = x;
  std::fill(stats.begin() + axis, stats.end(), 1);
  for (size_t i = 1; i < ctx.num_outputs(); ++i) ctx.set_output(i, DType::kFloat32, stats);
}

}  // namespace

OMNI_REGISTER_OP(layer_norm, {.op = "LayerNormalization",
                              .min_inputs = 2,
                              .max_inputs = 3,
                              .max_outputs = 3,
                              .attrs = {{"axis", AttrType::kInt, int64_t{-1}},
                                        {"epsilon", AttrType::kFloat, 1e-5f},
                                        {"stash_type", AttrType::kInt, int64_t{1}}},
                              .infer = infer_layer_norm});

}  // namespace omni::graph
