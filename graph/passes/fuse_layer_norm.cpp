// The LayerNorm decomposition that opset<17 exports emit (torch.nn.LayerNorm at opset 13-16):
//
//   mean = ReduceMean(x, axes)            d = Sub(x, mean)
//   var  = ReduceMean(Pow(d, 2), axes)    y = Div(d, Sqrt(Add(var, eps)))
//   [y = Mul(y, gamma)]  [y = Add(y, beta)]
//
// over axes that are a suffix [axis, rank), keepdims=1 -> LayerNormalization(x, gamma or ones,
// beta?, axis, epsilon). Mul/Add operands may come in either order.
#include <algorithm>
#include <numeric>
#include <span>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;
using passes::kNoNode;

// ReduceMean's axes, normalized and sorted; all axes when the attribute is absent.
std::vector<int64_t> reduced_axes(const Node& reduce, int64_t rank) {
  std::vector<int64_t> axes;
  if (reduce.find_attr("axes")) {
    for (int64_t a : reduce.attr_ints("axes")) axes.push_back(normalize_axis(a, rank, reduce.label()));
  } else {
    axes.resize(static_cast<size_t>(rank));
    std::iota(axes.begin(), axes.end(), 0);
  }
  std::sort(axes.begin(), axes.end());
  return axes;
}

// The node that is the sole consumer of `id`, if it has type `op`; else kNoNode.
int64_t next_of(const Graph& graph, const GraphIndex& index, ValueId id, std::string_view op) {
  const int64_t next = index.sole_consumer(id);
  return next != kNoNode && graph.nodes[static_cast<size_t>(next)].op == op ? next : kNoNode;
}

bool fuse(Graph& graph, const GraphIndex& index, size_t n) {
  const Node& mean = graph.nodes[n];
  if (mean.op != "ReduceMean" || mean.attr_int("keepdims", 1) != 1) return false;
  const ValueId x = mean.inputs[0];
  const Shape x_shape = graph.value(x).shape;
  const auto rank = static_cast<int64_t>(x_shape.size());
  if (graph.value(x).dtype != DType::kFloat32 || rank == 0) return false;
  const std::vector<int64_t> axes = reduced_axes(mean, rank);
  // A suffix of the axes: rank - k, ..., rank - 1.
  for (size_t i = 0; i < axes.size(); ++i) {
    if (axes[i] != rank - static_cast<int64_t>(axes.size() - i)) return false;
  }
  if (axes.empty()) return false;
  const int64_t axis = axes.front();

  const int64_t sub = next_of(graph, index, mean.outputs[0], "Sub");
  if (sub == kNoNode || graph.nodes[sub].inputs[0] != x || graph.nodes[sub].inputs[1] != mean.outputs[0]) return false;
  const ValueId d = graph.nodes[sub].outputs[0];
  if (!index.used_exactly(d, 2) || graph.value(d).shape != x_shape) return false;
  int64_t pow = kNoNode, div = kNoNode;
  for (const passes::Use& use : index.uses(d)) {
    const std::string& op = graph.nodes[use.node].op;
    if (op == "Pow" && use.slot == 0) pow = static_cast<int64_t>(use.node);
    if (op == "Div" && use.slot == 0) div = static_cast<int64_t>(use.node);
  }
  if (pow == kNoNode || div == kNoNode) return false;
  const ValueId exponent = graph.nodes[pow].inputs[1];
  if (numel(graph.value(exponent).shape) != 1 || !passes::constant_all_equal(graph, exponent, 2.0)) return false;

  const int64_t var = next_of(graph, index, graph.nodes[pow].outputs[0], "ReduceMean");
  if (var == kNoNode || graph.nodes[var].attr_int("keepdims", 1) != 1 ||
      reduced_axes(graph.nodes[var], rank) != axes) {
    return false;
  }
  const int64_t add_eps = next_of(graph, index, graph.nodes[var].outputs[0], "Add");
  if (add_eps == kNoNode) return false;
  const std::optional<float> epsilon =
      passes::constant_scalar(graph, passes::other_input(graph.nodes[add_eps], graph.nodes[var].outputs[0]));
  if (!epsilon || *epsilon < 0) return false;
  const int64_t sqrt = next_of(graph, index, graph.nodes[add_eps].outputs[0], "Sqrt");
  if (sqrt == kNoNode || index.sole_consumer(graph.nodes[sqrt].outputs[0]) != div ||
      graph.nodes[div].inputs[1] != graph.nodes[sqrt].outputs[0]) {
    return false;
  }
  std::vector<size_t> absorbed = {n, static_cast<size_t>(sub), static_cast<size_t>(pow), static_cast<size_t>(var),
                                  static_cast<size_t>(add_eps), static_cast<size_t>(sqrt), static_cast<size_t>(div)};

  Node fused{"LayerNormalization", mean.name, {x, kNoValue}, {graph.nodes[div].outputs[0]}, {}};
  fused.attrs["axis"] = axis;
  fused.attrs["epsilon"] = *epsilon;
  // Take in Mul(gamma) and then Add(beta) where LayerNormalization can express them.
  const int64_t mul = next_of(graph, index, fused.outputs[0], "Mul");
  if (mul != kNoNode) {
    Node candidate = fused;
    candidate.inputs[1] = passes::other_input(graph.nodes[mul], fused.outputs[0]);
    candidate.outputs = graph.nodes[mul].outputs;
    if (candidate.inputs[1] != kNoValue && passes::infers_to(graph, candidate, {x_shape}) &&
        graph.value(candidate.outputs[0]).shape == x_shape) {
      fused = std::move(candidate);
      absorbed.push_back(static_cast<size_t>(mul));
    }
  }
  if (fused.inputs[1] == kNoValue) {  // no gamma: a Scale of ones (from here on the rule rewrites)
    const Shape normalized(x_shape.begin() + axis, x_shape.end());
    const std::vector<float> ones(static_cast<size_t>(numel(normalized)), 1.0f);
    fused.inputs[1] = graph.add_constant<float>(passes::fresh_name(graph, fused.name + "_scale"), normalized,
                                                std::span<const float>(ones));
  }
  const int64_t add_beta = next_of(graph, index, fused.outputs[0], "Add");
  if (add_beta != kNoNode) {
    Node candidate = fused;
    candidate.inputs.push_back(passes::other_input(graph.nodes[add_beta], fused.outputs[0]));
    candidate.outputs = graph.nodes[add_beta].outputs;
    if (candidate.inputs[2] != kNoValue && passes::infers_to(graph, candidate, {x_shape}) &&
        graph.value(candidate.outputs[0]).shape == x_shape) {
      fused = std::move(candidate);
      absorbed.push_back(static_cast<size_t>(add_beta));
    }
  }
  passes::replace_nodes(graph, absorbed, {std::move(fused)});
  return true;
}

}  // namespace

int fuse_layer_norm(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
