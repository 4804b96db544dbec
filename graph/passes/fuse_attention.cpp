// Scaled-dot-product attention as torch.nn.MultiheadAttention (PyTorch 1.13) exports it. With
// Q [L, N, E], K [S, N, E], V [S, N, Ev] the projected inputs (seq-first, as MHA works
// internally; batch_first models transpose before this), H heads, d = E / H, B = N * H:
//
//   q  = Transpose[1,0,2](Reshape(Q, [L, B, d]))      [B, L, d]
//   kt = Transpose[1,2,0](Reshape(K, [S, B, d]))      [B, d, S]
//   v  = Transpose[1,0,2](Reshape(V, [S, B, dv]))     [B, S, dv]
//   s  = MatMul(q * c1, kt) * c2                      scalar Mul/Div scales, each optional
//   p  = Softmax(s [+ mask], axis = -1)
//   y  = Transpose[1,0,2](MatMul(p, v))               [L, B, dv]
//
// becomes Attention(Q, K, V, mask?, num_heads = H, scale = c1 * c2) -> [L, N, Ev], and a
// Reshape to y's [L, B, dv] for y's consumers (usually a Reshape to [L * N, Ev] that then
// collapses with it).
#include <cmath>
#include <optional>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;
using passes::kNoNode;

// Q/K/V as the pattern sees them: source -> Reshape -> Transpose(perm), both intermediates.
struct HeadSplit {
  ValueId source = kNoValue;
  Shape split;  // the Reshape's output shape [seq, B, head dim]
  size_t reshape = 0, transpose = 0;
};

std::optional<HeadSplit> head_split(const Graph& graph, const GraphIndex& index, ValueId id,
                                    const std::vector<int64_t>& perm) {
  const int64_t t = index.sole_producer(id, "Transpose");
  if (t == kNoNode || graph.nodes[t].attr_ints("perm") != perm) return std::nullopt;
  const int64_t r = index.sole_producer(graph.nodes[t].inputs[0], "Reshape");
  if (r == kNoNode) return std::nullopt;
  HeadSplit h{graph.nodes[r].inputs[0], graph.value(graph.nodes[r].outputs[0]).shape, static_cast<size_t>(r),
              static_cast<size_t>(t)};
  if (h.split.size() != 3 || graph.value(h.source).shape.size() != 3) return std::nullopt;
  return h;
}

// `node` as x * c or x / c with c a float32 scalar constant: x and the factor it applies.
std::optional<std::pair<ValueId, double>> scalar_scaling(const Graph& graph, const Node& node) {
  if (node.op == "Div") {
    const std::optional<float> c = passes::constant_scalar(graph, node.inputs[1]);
    if (c && *c != 0.0f) return std::pair{node.inputs[0], 1.0 / static_cast<double>(*c)};
  } else if (node.op == "Mul") {
    for (size_t k : {1, 0}) {
      const std::optional<float> c = passes::constant_scalar(graph, node.inputs[k]);
      if (c) return std::pair{node.inputs[1 - k], static_cast<double>(*c)};
    }
  }
  return std::nullopt;
}

// If `id` is written by a scalar scaling node and used once, steps back through it.
ValueId skip_scaling(const Graph& graph, const GraphIndex& index, ValueId id, double& scale,
                     std::vector<size_t>& absorbed) {
  const int64_t p = index.producer(id);
  if (p == kNoNode || !index.used_exactly(id, 1)) return id;
  const auto scaling = scalar_scaling(graph, graph.nodes[p]);
  if (!scaling || graph.value(scaling->first).shape != graph.value(id).shape) return id;
  scale *= scaling->second;
  absorbed.push_back(static_cast<size_t>(p));
  return scaling->first;
}

// Whether `id` is the (maybe scaled) MatMul of the scores: the Add operand that is not the mask.
bool is_scores(const Graph& graph, const GraphIndex& index, ValueId id) {
  const int64_t p = index.producer(id);
  if (p == kNoNode) return false;
  if (graph.nodes[p].op == "MatMul") return true;
  const auto scaling = scalar_scaling(graph, graph.nodes[p]);
  return scaling && index.producer(scaling->first) != kNoNode &&
         graph.nodes[index.producer(scaling->first)].op == "MatMul";
}

bool fuse(Graph& graph, const GraphIndex& index, size_t n) {
  const Node& softmax = graph.nodes[n];
  if (softmax.op != "Softmax") return false;
  const ValueId probabilities = softmax.outputs[0];
  const Shape scores_shape = graph.value(softmax.inputs[0]).shape;
  if (scores_shape.size() != 3 || normalize_axis(softmax.attr_int("axis", -1), 3, softmax.label()) != 2) return false;
  std::vector<size_t> absorbed = {n};
  double scale = 1.0;

  ValueId cur = softmax.inputs[0];
  if (!index.used_exactly(cur, 1)) return false;
  ValueId mask = kNoValue;
  if (const int64_t add = index.producer(cur); add != kNoNode && graph.nodes[add].op == "Add") {
    const Node& add_node = graph.nodes[add];
    for (size_t slot : {0, 1}) {
      const ValueId candidate = add_node.inputs[slot];
      if (candidate != add_node.inputs[1 - slot] && index.used_exactly(candidate, 1) &&
          is_scores(graph, index, candidate) && graph.value(candidate).shape == scores_shape) {
        mask = add_node.inputs[1 - slot];
        cur = candidate;
        break;
      }
    }
    if (mask == kNoValue || graph.value(mask).dtype != DType::kFloat32) return false;
    absorbed.push_back(static_cast<size_t>(add));
  }
  cur = skip_scaling(graph, index, cur, scale, absorbed);
  const int64_t scores = index.sole_producer(cur, "MatMul");
  if (scores == kNoNode) return false;
  absorbed.push_back(static_cast<size_t>(scores));
  const ValueId q_scaled = graph.nodes[scores].inputs[0];
  const ValueId k_transposed = graph.nodes[scores].inputs[1];
  const ValueId q_split = skip_scaling(graph, index, q_scaled, scale, absorbed);

  const int64_t context = index.sole_consumer(probabilities);
  if (context == kNoNode || graph.nodes[context].op != "MatMul" || graph.nodes[context].inputs[0] != probabilities) {
    return false;
  }
  const int64_t merge = index.sole_consumer(graph.nodes[context].outputs[0]);
  if (merge == kNoNode || graph.nodes[merge].op != "Transpose" ||
      graph.nodes[merge].attr_ints("perm") != std::vector<int64_t>{1, 0, 2}) {
    return false;
  }
  const auto q = head_split(graph, index, q_split, {1, 0, 2});
  const auto k = head_split(graph, index, k_transposed, {1, 2, 0});
  const auto v = head_split(graph, index, graph.nodes[context].inputs[1], {1, 0, 2});
  if (!q || !k || !v) return false;

  // Shapes: Q [L, N, E] split to [L, B, d] with B = N * H, E = H * d; likewise K and V.
  const Shape& qs = graph.value(q->source).shape;
  const Shape& ks = graph.value(k->source).shape;
  const Shape& vs = graph.value(v->source).shape;
  const int64_t seq_q = qs[0], batch = qs[1], embed = qs[2], seq_k = ks[0];
  const int64_t heads_batch = q->split[1], head_dim = q->split[2], value_dim = v->split[2];
  if (head_dim <= 0 || value_dim <= 0 || embed % head_dim != 0) return false;
  const int64_t heads = embed / head_dim;
  const bool consistent = q->split == Shape{seq_q, batch * heads, head_dim} && ks == Shape{seq_k, batch, embed} &&
                          k->split == Shape{seq_k, heads_batch, head_dim} && vs == Shape{seq_k, batch, heads * value_dim} &&
                          v->split == Shape{seq_k, heads_batch, value_dim};
  if (!consistent) return false;
  const ValueId out = graph.nodes[merge].outputs[0];
  const Shape out_shape = graph.value(out).shape;  // [L, B, dv]
  const Shape attention_shape = {seq_q, batch, heads * value_dim};

  Node attention{"Attention", graph.nodes[scores].name, {q->source, k->source, v->source}, {}, {}};
  if (mask != kNoValue) attention.inputs.push_back(mask);
  attention.attrs["num_heads"] = heads;
  attention.attrs["scale"] = static_cast<float>(scale);
  // The check runs against a stand-in output; the real value is added once the match is sure.
  attention.outputs = {out};
  if (!passes::infers_to(graph, attention, {attention_shape})) return false;
  for (const HeadSplit* h : {&*q, &*k, &*v}) {
    absorbed.push_back(h->reshape);
    absorbed.push_back(h->transpose);
  }
  absorbed.push_back(static_cast<size_t>(context));
  absorbed.push_back(static_cast<size_t>(merge));

  const std::string name = attention.name;
  attention.outputs = {graph.add_value(passes::fresh_name(graph, graph.value(out).name + "_attention"),
                                       DType::kFloat32, attention_shape)};
  const ValueId split_shape = passes::add_shape_constant(graph, graph.value(out).name + "_shape", out_shape);
  Node reshape{"Reshape", name + "_heads", {attention.outputs[0], split_shape}, {out}, {}};
  passes::replace_nodes(graph, absorbed, {std::move(attention), std::move(reshape)});
  return true;
}

}  // namespace

int fuse_attention(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
