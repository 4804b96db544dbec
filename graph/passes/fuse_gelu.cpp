// The exact (erf) GELU, y = x * 0.5 * (1 + erf(x / sqrt(2))), in the forms exporters emit:
//   the erf argument:  Div(x, sqrt2)  or  Mul(x, 1/sqrt2)
//   a = Add(Erf(.), 1)
//   y = Mul(Mul(x, a), 0.5)   (torch.nn.GELU)      y = Mul(Mul(x, 0.5), a)   (TF, Keras)
//   y = Mul(Mul(a, 0.5), x)
// with any operand order in each Add/Mul, becomes Gelu(x).
#include <cmath>
#include <optional>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;
using passes::kNoNode;

bool is_scalar(const Graph& graph, ValueId id, double value) {
  const std::optional<float> c = passes::constant_scalar(graph, id);
  return c && passes::nearly_equal(*c, value);
}

// The operand of Mul node `mul` that is not the scalar constant `value`, or kNoValue.
ValueId scaled_operand(const Graph& graph, const Node& mul, double value) {
  if (mul.op != "Mul") return kNoValue;
  if (is_scalar(graph, mul.inputs[1], value)) return mul.inputs[0];
  if (is_scalar(graph, mul.inputs[0], value)) return mul.inputs[1];
  return kNoValue;
}

bool fuse(Graph& graph, const GraphIndex& index, size_t n) {
  const Node& erf = graph.nodes[n];
  if (erf.op != "Erf") return false;
  const int64_t scale = index.producer(erf.inputs[0]);
  if (scale == kNoNode || !index.used_exactly(erf.inputs[0], 1)) return false;
  const Node& scale_node = graph.nodes[static_cast<size_t>(scale)];
  ValueId x = kNoValue;
  if (scale_node.op == "Div" && is_scalar(graph, scale_node.inputs[1], std::sqrt(2.0))) {
    x = scale_node.inputs[0];
  } else {
    x = scaled_operand(graph, scale_node, 1.0 / std::sqrt(2.0));
  }
  if (x == kNoValue || graph.value(x).dtype != DType::kFloat32) return false;
  const Shape& shape = graph.value(x).shape;
  std::vector<size_t> absorbed = {static_cast<size_t>(scale), n};

  const int64_t add = index.sole_consumer(erf.outputs[0]);
  if (add == kNoNode || graph.nodes[add].op != "Add" ||
      !is_scalar(graph, passes::other_input(graph.nodes[add], erf.outputs[0]), 1.0)) {
    return false;
  }
  const ValueId a = graph.nodes[add].outputs[0];
  absorbed.push_back(static_cast<size_t>(add));
  const int64_t mul = index.sole_consumer(a);
  if (mul == kNoNode || graph.nodes[mul].op != "Mul") return false;
  absorbed.push_back(static_cast<size_t>(mul));
  const ValueId t = passes::other_input(graph.nodes[mul], a);
  if (t == kNoValue) return false;

  ValueId y = kNoValue;
  const int64_t half_x = index.sole_producer(t, "Mul");
  if (t == x) {  // (x * a) * 0.5
    const int64_t last = index.sole_consumer(graph.nodes[mul].outputs[0]);
    if (last == kNoNode || scaled_operand(graph, graph.nodes[last], 0.5) != graph.nodes[mul].outputs[0]) return false;
    y = graph.nodes[last].outputs[0];
    absorbed.push_back(static_cast<size_t>(last));
  } else if (half_x != kNoNode && scaled_operand(graph, graph.nodes[half_x], 0.5) == x) {  // (x * 0.5) * a
    y = graph.nodes[mul].outputs[0];
    absorbed.push_back(static_cast<size_t>(half_x));
  } else if (is_scalar(graph, t, 0.5)) {  // (a * 0.5) * x
    const ValueId h = graph.nodes[mul].outputs[0];
    const int64_t last = index.sole_consumer(h);
    if (last == kNoNode || graph.nodes[last].op != "Mul" || passes::other_input(graph.nodes[last], h) != x) return false;
    y = graph.nodes[last].outputs[0];
    absorbed.push_back(static_cast<size_t>(last));
  } else {
    return false;
  }
  // Every intermediate keeps x's shape (a scalar of shape [1] could otherwise grow a rank-0 x).
  for (size_t node : absorbed) {
    if (graph.value(graph.nodes[node].outputs[0]).shape != shape) return false;
  }
  Node gelu{"Gelu", erf.name, {x}, {y}, {}};
  passes::replace_nodes(graph, absorbed, {std::move(gelu)});
  return true;
}

}  // namespace

int fuse_gelu(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
