// Add -> Relu (float32) becomes AddRelu: one pass over the data instead of two.
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

bool fuse(Graph& graph, const passes::GraphIndex& index, size_t n) {
  const Node& relu = graph.nodes[n];
  if (relu.op != "Relu") return false;
  const int64_t a = index.sole_producer(relu.inputs[0], "Add");
  if (a == passes::kNoNode) return false;
  const Node& add = graph.nodes[static_cast<size_t>(a)];
  if (graph.value(add.inputs[0]).dtype != DType::kFloat32) return false;
  Node fused{"AddRelu", add.name, add.inputs, relu.outputs, {}};
  passes::replace_nodes(graph, {static_cast<size_t>(a), n}, {std::move(fused)});
  return true;
}

}  // namespace

int fuse_add_relu(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
