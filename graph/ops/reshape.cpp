// Ops that keep the bytes and change only the shape: Reshape, Flatten, Squeeze, Unsqueeze.
// Their shape-like inputs (Reshape's shape, Squeeze/Unsqueeze's axes) must be constants.
#include <algorithm>
#include <optional>

#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// numel(shape), with a failure reported as this node's.
int64_t node_numel(const InferContext& ctx, const Shape& shape) {
  try {
    return numel(shape);
  } catch (const Error& e) {
    ctx.require(false, e.what());
  }
  return 0;
}

void require_1d(const InferContext& ctx, size_t i, const char* what) {
  ctx.require(ctx.input_shape(i).size() == 1,
              std::string(what) + " must be a 1-D tensor, got shape " + to_string(ctx.input_shape(i)));
}

// Reshape: a 0 copies the input dim at the same index (allowzero=0) or is a literal 0
// (allowzero=1); one -1 takes whatever the element count leaves.
void infer_reshape(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  require_1d(ctx, 1, "shape");
  const std::vector<int64_t> requested = ctx.constant_ints(1);
  const int64_t allowzero = ctx.node().attr_int("allowzero", 0);
  ctx.require(allowzero == 0 || allowzero == 1, "allowzero must be 0 or 1, got " + std::to_string(allowzero));
  Shape out(requested.size());
  std::optional<size_t> inferred;
  for (size_t i = 0; i < requested.size(); ++i) {
    const int64_t d = requested[i];
    if (d == -1) {
      ctx.require(!inferred, "shape " + to_string(requested) + " has more than one -1");
      inferred = i;
      out[i] = 1;
    } else if (d == 0 && allowzero == 0) {
      ctx.require(i < in.size(), "shape " + to_string(requested) + " copies dim " + std::to_string(i) +
                                     " (a 0) but the input " + to_string(in) + " has rank " +
                                     std::to_string(in.size()));
      out[i] = in[i];
    } else {
      ctx.require(d >= 0, "shape " + to_string(requested) + " has the invalid dim " + std::to_string(d));
      out[i] = d;
    }
  }
  ctx.require(!(allowzero == 1 && inferred && std::count(requested.begin(), requested.end(), 0) > 0),
              "with allowzero=1, shape " + to_string(requested) + " must not hold both 0 and -1");
  const int64_t in_count = node_numel(ctx, in);
  const int64_t known_count = node_numel(ctx, out);  // the -1 counts as 1 here
  if (inferred) {
    ctx.require(known_count != 0,
                "cannot infer the -1 of shape " + to_string(requested) + ": the other dims hold no elements");
    ctx.require(in_count % known_count == 0, "cannot reshape " + to_string(in) + " to " + to_string(requested) +
                                                 ": the element counts do not divide");
    out[*inferred] = in_count / known_count;
  } else {
    ctx.require(in_count == known_count, "cannot reshape " + to_string(in) + " (" + std::to_string(in_count) +
                                             " elements) to " + to_string(out) + " (" + std::to_string(known_count) +
                                             " elements)");
  }
  ctx.set_output(0, ctx.input_dtype(0), out);
}

// Flatten: [d_0 * ... * d_{axis-1}, d_axis * ... * d_{rank-1}], axis in [-rank, rank].
void infer_flatten(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const auto rank = static_cast<int64_t>(in.size());
  int64_t axis = ctx.node().attr_int("axis", 1);
  ctx.require(axis >= -rank && axis <= rank, "axis " + std::to_string(axis) + " is out of range [-" +
                                                 std::to_string(rank) + ", " + std::to_string(rank) + "]");
  if (axis < 0) axis += rank;
  const int64_t outer = node_numel(ctx, Shape(in.begin(), in.begin() + axis));
  const int64_t inner = node_numel(ctx, Shape(in.begin() + axis, in.end()));
  ctx.set_output(0, ctx.input_dtype(0), {outer, inner});
}

// The distinct normalized axes of input 1, each in [0, rank).
std::vector<int64_t> constant_axes(const InferContext& ctx, int64_t rank) {
  require_1d(ctx, 1, "axes");
  std::vector<int64_t> axes = ctx.constant_ints(1);
  for (int64_t& a : axes) a = normalize_axis(a, rank, ctx.node().label() + ": axes");
  std::vector<int64_t> sorted = axes;
  std::sort(sorted.begin(), sorted.end());
  ctx.require(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(),
              "axes " + to_string(ctx.constant_ints(1)) + " repeat an axis");
  return axes;
}

// Squeeze: drops the listed dims (each must be 1), or every dim of 1 when axes is absent or empty.
void infer_squeeze(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  std::vector<bool> drop(in.size(), false);
  const bool listed = ctx.has_input(1) && node_numel(ctx, ctx.input_shape(1)) > 0;
  if (listed) {
    for (int64_t a : constant_axes(ctx, static_cast<int64_t>(in.size()))) {
      ctx.require(in[static_cast<size_t>(a)] == 1,
                  "cannot squeeze axis " + std::to_string(a) + " of shape " + to_string(in) + ": its dim is not 1");
      drop[static_cast<size_t>(a)] = true;
    }
  } else {
    if (ctx.has_input(1)) require_1d(ctx, 1, "axes");
    for (size_t i = 0; i < in.size(); ++i) drop[i] = in[i] == 1;
  }
  Shape out;
  for (size_t i = 0; i < in.size(); ++i) {
    if (!drop[i]) out.push_back(in[i]);
  }
  ctx.set_output(0, ctx.input_dtype(0), out);
}

// Unsqueeze: inserts dims of 1 at the listed positions of the output (rank + len(axes)).
void infer_unsqueeze(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const size_t out_rank = in.size() + static_cast<size_t>(node_numel(ctx, ctx.input_shape(1)));
  std::vector<bool> inserted(out_rank, false);
  for (int64_t a : constant_axes(ctx, static_cast<int64_t>(out_rank))) inserted[static_cast<size_t>(a)] = true;
  Shape out(out_rank);
  auto next = in.begin();
  for (size_t i = 0; i < out_rank; ++i) out[i] = inserted[i] ? 1 : *next++;
  ctx.set_output(0, ctx.input_dtype(0), out);
}

}  // namespace

OMNI_REGISTER_OP(reshape, {.op = "Reshape",
                           .min_inputs = 2,
                           .max_inputs = 2,
                           .attrs = {{"allowzero", AttrType::kInt, int64_t{0}}},
                           .infer = infer_reshape});
OMNI_REGISTER_OP(flatten, {.op = "Flatten", .attrs = {{"axis", AttrType::kInt, int64_t{1}}}, .infer = infer_flatten});
OMNI_REGISTER_OP(squeeze, {.op = "Squeeze", .min_inputs = 1, .max_inputs = 2, .infer = infer_squeeze});
OMNI_REGISTER_OP(unsqueeze, {.op = "Unsqueeze", .min_inputs = 2, .max_inputs = 2, .infer = infer_unsqueeze});

}  // namespace omni::graph
