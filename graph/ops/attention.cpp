// Attention (ours, made by graph/passes/fuse_attention.cpp): multi-head scaled-dot-product
// attention on already projected, seq-first inputs (the layout torch.nn.MultiheadAttention
// computes in):
//   Q [Lq, N, H * Dk], K [Lk, N, H * Dk], V [Lk, N, H * Dv], optional mask (float32, added to
//   the scores; broadcasts to [N * H, Lq, Lk], batch-and-head index b = n * H + h)
//   Y [Lq, N, H * Dv]:  Y[i, n, h*Dv + e] = sum_j softmax_j(scale * <Q[i, n, h], K[j, n, h]>
//                                                          + mask[b, i, j]) * V[j, n, h*Dv + e]
// Attributes: num_heads H (required, >= 1), scale (default 1 / sqrt(Dk)).
#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_attention(InferContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i)) ctx.require_dtype(i, {DType::kFloat32});
  }
  const Shape& q = ctx.input_shape(0);
  const Shape& k = ctx.input_shape(1);
  const Shape& v = ctx.input_shape(2);
  ctx.require(q.size() == 3 && k.size() == 3 && v.size() == 3, "Q " + to_string(q) + ", K " + to_string(k) + " and V " +
                                                                   to_string(v) + " must be [seq, batch, embed]");
  const int64_t heads = ctx.node().attr_int("num_heads", 0);
  ctx.require(heads >= 1, "num_heads must be at least 1, got " + std::to_string(heads));
  ctx.require(k[1] == q[1] && v[1] == q[1], "Q " + to_string(q) + ", K " + to_string(k) + " and V " + to_string(v) +
                                                " must share the batch dim 1");
  ctx.require(v[0] == k[0], "K " + to_string(k) + " and V " + to_string(v) + " must share the sequence length");
  ctx.require(k[2] == q[2], "Q " + to_string(q) + " and K " + to_string(k) + " must share the embedding size");
  ctx.require(q[2] % heads == 0 && v[2] % heads == 0, "the embedding sizes of Q " + to_string(q) + " and V " +
                                                          to_string(v) + " must divide into " + std::to_string(heads) +
                                                          " heads");
  if (ctx.has_input(3)) {
    const Shape scores = {q[1] * heads, q[0], k[0]};
    bool broadcasts = false;
    try {
      broadcasts = broadcast_shapes(ctx.input_shape(3), scores) == scores;
    } catch (const Error&) {
    }
    ctx.require(broadcasts, "the mask " + to_string(ctx.input_shape(3)) + " does not broadcast to the scores " +
                                to_string(scores));
  }
  ctx.set_output(0, DType::kFloat32, {q[0], q[1], v[2]});
}

}  // namespace

OMNI_REGISTER_OP(attention, {.op = "Attention",
                             .min_inputs = 3,
                             .max_inputs = 4,
                             .attrs = {{"num_heads", AttrType::kInt, std::nullopt, true}, {"scale", AttrType::kFloat}},
                             .infer = infer_attention});

}  // namespace omni::graph
