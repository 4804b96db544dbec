// Dead-node elimination: a node lives if one of its outputs is a graph output or an input of
// a live node; everything else goes, and with it the constants and values nothing uses.
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {

int eliminate_dead_nodes(Graph& graph) {
  const passes::GraphIndex index(graph);
  std::vector<bool> live_value(graph.values.size(), false);
  std::vector<bool> live_node(graph.nodes.size(), false);
  std::vector<ValueId> pending(graph.outputs.begin(), graph.outputs.end());
  while (!pending.empty()) {
    const ValueId id = pending.back();
    pending.pop_back();
    if (live_value[static_cast<size_t>(id)]) continue;
    live_value[static_cast<size_t>(id)] = true;
    const int64_t producer = index.producer(id);
    if (producer == passes::kNoNode || live_node[static_cast<size_t>(producer)]) continue;
    live_node[static_cast<size_t>(producer)] = true;
    for (ValueId input : graph.nodes[static_cast<size_t>(producer)].inputs) {
      if (input != kNoValue) pending.push_back(input);
    }
  }
  std::vector<size_t> dead;
  for (size_t n = 0; n < graph.nodes.size(); ++n) {
    if (!live_node[n]) dead.push_back(n);
  }
  passes::replace_nodes(graph, dead, {});
  return static_cast<int>(dead.size()) + passes::drop_unused_values(graph);
}

}  // namespace omni::graph
