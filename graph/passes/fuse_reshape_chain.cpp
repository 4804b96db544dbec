// Reshape-like ops (Reshape, Flatten, Squeeze, Unsqueeze) keep the bytes and change only the
// shape, so a chain of them is one Reshape to the last shape, and one that keeps the shape is
// no op at all. MatMul+Add -> Gemm on transformer activations leaves such chains behind.
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;

bool is_reshape_like(const Node& node) {
  return node.op == "Reshape" || node.op == "Flatten" || node.op == "Squeeze" || node.op == "Unsqueeze";
}

bool collapse(Graph& graph, const GraphIndex& index, size_t n) {
  if (!is_reshape_like(graph.nodes[n])) return false;
  const ValueId x = graph.nodes[n].inputs[0];
  const ValueId out = graph.nodes[n].outputs[0];
  if (graph.value(x).shape == graph.value(out).shape) return passes::bypass_node(graph, index, n, x);
  const int64_t inner = index.producer(x);
  if (inner == passes::kNoNode || !is_reshape_like(graph.nodes[static_cast<size_t>(inner)])) return false;
  const ValueId source = graph.nodes[static_cast<size_t>(inner)].inputs[0];
  const Shape out_shape = graph.value(out).shape;
  const ValueId shape = passes::add_shape_constant(graph, graph.value(out).name + "_shape", out_shape);
  Node reshape{"Reshape", graph.nodes[n].name, {source, shape}, {out}, {}};
  std::vector<size_t> remove = {n};
  // The inner op goes too unless someone else reads its output.
  if (index.used_exactly(x, 1)) remove.push_back(static_cast<size_t>(inner));
  passes::replace_nodes(graph, remove, {std::move(reshape)});
  return true;
}

}  // namespace

int fuse_reshape_chain(Graph& graph) { return passes::rewrite_until_stable(graph, collapse); }

}  // namespace omni::graph
