#include "omni/graph/output_heads.h"

#include <algorithm>
#include <array>

namespace omni::graph {

bool is_layer(std::string_view op) {
  static constexpr std::array<std::string_view, 6> kLayers = {"Gemm", "MatMul", "Conv", "FusedConv", "LSTM", "GRU"};
  return std::find(kLayers.begin(), kLayers.end(), op) != kLayers.end();
}

std::vector<bool> output_heads(const Graph& graph) {
  std::vector<int> producer(graph.values.size(), -1);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    for (ValueId v : graph.nodes[i].outputs) {
      if (v != kNoValue) producer[static_cast<size_t>(v)] = static_cast<int>(i);
    }
  }
  // Back from the outputs through nodes that are not layers; each layer met is a head.
  std::vector<bool> heads(graph.nodes.size(), false), seen(graph.nodes.size(), false);
  std::vector<ValueId> pending(graph.outputs.begin(), graph.outputs.end());
  while (!pending.empty()) {
    const ValueId v = pending.back();
    pending.pop_back();
    const int p = v == kNoValue ? -1 : producer[static_cast<size_t>(v)];
    if (p < 0 || seen[static_cast<size_t>(p)]) continue;
    seen[static_cast<size_t>(p)] = true;
    const Node& node = graph.nodes[static_cast<size_t>(p)];
    if (is_layer(node.op)) {
      heads[static_cast<size_t>(p)] = true;
      continue;
    }
    pending.insert(pending.end(), node.inputs.begin(), node.inputs.end());
  }
  return heads;
}

}  // namespace omni::graph
