// Removes nodes whose output is their input: Identity, inference Dropout, and Mul/Div by a
// constant of all ones that broadcasts to nothing new (the exporter's baddbmm writes
// `scores * 1.0 + mask * 1.0`). x * 1 and x / 1 are exact in IEEE arithmetic.
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;

// The input that flows through `node` unchanged, or kNoValue.
ValueId pass_through_input(const Graph& graph, const GraphIndex& index, const Node& node) {
  if (node.op == "Identity") return node.inputs[0];
  if (node.op == "Dropout") {
    // The mask output (all true in inference) must be unused for the node to go.
    if (node.outputs.size() > 1 && (index.is_graph_output(node.outputs[1]) || !index.uses(node.outputs[1]).empty())) {
      return kNoValue;
    }
    return node.inputs[0];
  }
  if (node.op != "Mul" && node.op != "Div") return kNoValue;
  const Value& out = graph.value(node.outputs[0]);
  auto unchanged = [&](ValueId x) { return graph.value(x).shape == out.shape && graph.value(x).dtype == out.dtype; };
  // Div only by ones (1 / x is no identity); Mul by ones on either side.
  for (size_t ones : node.op == "Mul" ? std::vector<size_t>{1, 0} : std::vector<size_t>{1}) {
    const ValueId x = node.inputs[1 - ones];
    if (passes::constant_all_equal(graph, node.inputs[ones], 1.0) && unchanged(x)) return x;
  }
  return kNoValue;
}

bool remove_one(Graph& graph, const GraphIndex& index, size_t n) {
  const ValueId through = pass_through_input(graph, index, graph.nodes[n]);
  return through != kNoValue && passes::bypass_node(graph, index, n, through);
}

}  // namespace

int remove_identity(Graph& graph) { return passes::rewrite_until_stable(graph, remove_one); }

}  // namespace omni::graph
