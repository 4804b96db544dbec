#include "precision_plan.h"

#include "omni/graph/output_heads.h"

namespace omni {

std::vector<kernels::Precision> node_precisions(const graph::Graph& graph, std::optional<kernels::Precision> precision,
                                                bool float32_heads) {
  std::vector<kernels::Precision> out;
  if (!precision) {
    for (const graph::Node& node : graph.nodes) {
      out.push_back(node.precision == DType::kBFloat16 ? kernels::Precision::kBf16
                    : node.precision == DType::kInt8   ? kernels::Precision::kInt8
                                                       : kernels::Precision::kFloat32);
    }
    return out;
  }
  out.assign(graph.nodes.size(), *precision);
  if (*precision == kernels::Precision::kFloat32 || !float32_heads) return out;
  const std::vector<bool> heads = graph::output_heads(graph);
  for (size_t i = 0; i < out.size(); ++i) {
    if (heads[i]) out[i] = kernels::Precision::kFloat32;
  }
  return out;
}

}  // namespace omni
