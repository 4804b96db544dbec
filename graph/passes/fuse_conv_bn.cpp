// Conv -> BatchNormalization (inference) folds into the Conv: with s = scale / sqrt(var + eps)
// per output channel, W'[m] = W[m] * s[m] and B'[m] = (B[m] - mean[m]) * s[m] + bias[m]
// (B = 0 without one), computed in double and rounded once.
#include <cmath>
#include <span>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;

bool is_float_constant(const Graph& graph, ValueId id) {
  return id != kNoValue && graph.value(id).is_constant() && graph.value(id).dtype == DType::kFloat32;
}

bool fold_batch_norm(Graph& graph, const GraphIndex& index, size_t n) {
  const Node& bn = graph.nodes[n];
  if (bn.op != "BatchNormalization" || bn.outputs.size() != 1 || bn.inputs.size() != 5 ||
      bn.attr_int("training_mode", 0) != 0) {
    return false;
  }
  const int64_t c = index.sole_producer(bn.inputs[0], "Conv");
  if (c == passes::kNoNode) return false;
  const Node& conv = graph.nodes[static_cast<size_t>(c)];
  if (!is_float_constant(graph, conv.inputs[1]) || (conv.has_input(2) && !is_float_constant(graph, conv.inputs[2]))) {
    return false;
  }
  for (size_t i = 1; i < 5; ++i) {
    if (!is_float_constant(graph, bn.inputs[i])) return false;
  }
  const Value& w = graph.value(conv.inputs[1]);
  const int64_t filters = w.shape[0];
  const int64_t per_filter = numel(w.shape) / filters;
  for (size_t i = 1; i < 5; ++i) {
    if (numel(graph.value(bn.inputs[i]).shape) != filters) return false;
  }
  const float* weights = w.constant->as<float>();
  const float* conv_bias = conv.has_input(2) ? graph.value(conv.inputs[2]).constant->as<float>() : nullptr;
  const float* scale = graph.value(bn.inputs[1]).constant->as<float>();
  const float* bias = graph.value(bn.inputs[2]).constant->as<float>();
  const float* mean = graph.value(bn.inputs[3]).constant->as<float>();
  const float* var = graph.value(bn.inputs[4]).constant->as<float>();
  const double epsilon = bn.attr_float("epsilon", 1e-5f);

  std::vector<float> folded_weights(static_cast<size_t>(numel(w.shape)));
  std::vector<float> folded_bias(static_cast<size_t>(filters));
  for (int64_t m = 0; m < filters; ++m) {
    const double s = static_cast<double>(scale[m]) / std::sqrt(static_cast<double>(var[m]) + epsilon);
    for (int64_t k = m * per_filter; k < (m + 1) * per_filter; ++k) {
      folded_weights[k] = static_cast<float>(weights[k] * s);
    }
    const double b = conv_bias ? conv_bias[m] : 0.0;
    folded_bias[m] = static_cast<float>((b - mean[m]) * s + bias[m]);
  }

  Node folded{"Conv", conv.name, {conv.inputs[0]}, {bn.outputs[0]}, conv.attrs};
  const Shape w_shape = w.shape;
  const std::string w_name = w.name;
  // add_constant may move the values: no references into graph.values past this point.
  folded.inputs.push_back(graph.add_constant<float>(passes::fresh_name(graph, w_name + "_bn_folded"), w_shape,
                                                    std::span<const float>(folded_weights)));
  folded.inputs.push_back(graph.add_constant<float>(passes::fresh_name(graph, folded.name + "_bias_bn_folded"),
                                                    {filters}, std::span<const float>(folded_bias)));
  passes::replace_nodes(graph, {static_cast<size_t>(c), n}, {std::move(folded)});
  return true;
}

}  // namespace

int fuse_conv_batch_norm(Graph& graph) { return passes::rewrite_until_stable(graph, fold_batch_norm); }

}  // namespace omni::graph
