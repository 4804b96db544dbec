// Conv -> [Add(residual)] -> [Relu] becomes one FusedConv: the residual (ResNet's shortcut)
// is added to the convolution before the activation. The residual must have exactly the Conv
// output's shape (no broadcasting) so FusedConv adds it element for element.
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;

bool fuse(Graph& graph, const GraphIndex& index, size_t n) {
  const Node& conv = graph.nodes[n];
  if (conv.op != "Conv") return false;
  std::vector<size_t> absorbed = {n};
  ValueId last = conv.outputs[0];
  const Shape& shape = graph.value(last).shape;
  ValueId residual = kNoValue;
  std::string activation;

  int64_t next = index.sole_consumer(last);
  if (next != passes::kNoNode && graph.nodes[static_cast<size_t>(next)].op == "Add") {
    const Node& add = graph.nodes[static_cast<size_t>(next)];
    const ValueId other = passes::other_input(add, last);
    if (other != kNoValue && graph.value(other).shape == shape && graph.value(other).dtype == DType::kFloat32 &&
        graph.value(add.outputs[0]).shape == shape) {
      residual = other;
      last = add.outputs[0];
      absorbed.push_back(static_cast<size_t>(next));
      next = index.sole_consumer(last);
    }
  }
  if (next != passes::kNoNode && graph.nodes[static_cast<size_t>(next)].op == "Relu") {
    activation = "Relu";
    last = graph.nodes[static_cast<size_t>(next)].outputs[0];
    absorbed.push_back(static_cast<size_t>(next));
  }
  if (absorbed.size() == 1) return false;

  Node fused{"FusedConv", conv.name, conv.inputs, {last}, conv.attrs};
  fused.inputs.resize(3, kNoValue);  // X, W, B (maybe omitted)
  if (residual != kNoValue) fused.inputs.push_back(residual);
  while (!fused.inputs.empty() && fused.inputs.back() == kNoValue) fused.inputs.pop_back();
  fused.attrs["activation"] = activation;
  passes::replace_nodes(graph, absorbed, {std::move(fused)});
  return true;
}

}  // namespace

int fuse_conv_activation(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
