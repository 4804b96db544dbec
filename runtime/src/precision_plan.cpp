#include "precision_plan.h"

#include <algorithm>
#include <array>
#include <string_view>

namespace omni {

namespace {

bool is_layer(std::string_view op) {
  static constexpr std::array<std::string_view, 6> kLayers = {"Gemm", "MatMul", "Conv", "FusedConv", "LSTM", "GRU"};
  return std::find(kLayers.begin(), kLayers.end(), op) != kLayers.end();
}

}  // namespace

std::vector<kernels::Precision> node_precisions(const graph::Graph& graph, kernels::Precision precision,
                                                bool float32_heads) {
  std::vector<kernels::Precision> out(graph.nodes.size(), precision);
  if (precision == kernels::Precision::kFloat32 || !float32_heads) return out;
  std::vector<int> producer(graph.values.size(), -1);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    for (graph::ValueId v : graph.nodes[i].outputs) {
      if (v != graph::kNoValue) producer[static_cast<size_t>(v)] = static_cast<int>(i);
    }
  }
  // Back from the outputs through nodes that are not layers; each layer met is a head.
  std::vector<bool> seen(graph.nodes.size(), false);
  std::vector<graph::ValueId> pending(graph.outputs.begin(), graph.outputs.end());
  while (!pending.empty()) {
    const graph::ValueId v = pending.back();
    pending.pop_back();
    const int p = v == graph::kNoValue ? -1 : producer[static_cast<size_t>(v)];
    if (p < 0 || seen[static_cast<size_t>(p)]) continue;
    seen[static_cast<size_t>(p)] = true;
    const graph::Node& node = graph.nodes[static_cast<size_t>(p)];
    if (is_layer(node.op)) {
      out[static_cast<size_t>(p)] = kernels::Precision::kFloat32;
      continue;
    }
    pending.insert(pending.end(), node.inputs.begin(), node.inputs.end());
  }
  return out;
}

}  // namespace omni
