// Constant folding, with shape inference done on the way: nodes are visited in topological
// order, each is inferred, then folded if it can be. So a Reshape whose shape input comes from
// Shape -> Gather -> Unsqueeze -> Concat (what PyTorch's exporter emits even for static shapes)
// is inferred only after that chain has become a constant.
#include <algorithm>
#include <optional>
#include <span>

#include "omni/error.h"
#include "omni/graph/op_schema.h"
#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

// Shape's output (opset 15): the input's dims [start, end), both clamped to [0, rank] after
// counting negative ones from the back, as the op's schema infers its length.
TensorData shape_of(const Node& node, const Shape& input) {
  const auto rank = static_cast<int64_t>(input.size());
  auto clamp_to_rank = [rank](int64_t i) { return std::clamp<int64_t>(i < 0 ? i + rank : i, 0, rank); };
  const int64_t start = clamp_to_rank(node.attr_int("start", 0));
  const int64_t end = std::max(start, clamp_to_rank(node.attr_int("end", rank)));
  const std::vector<int64_t> dims(input.begin() + start, input.begin() + end);
  return TensorData::copy_of(std::span<const int64_t>(dims));
}

// The folded outputs of an inferred node, or nothing if it stays.
std::optional<std::vector<TensorData>> fold(const Graph& graph, const Node& node, const PassOptions& options) {
  if (node.op == "Shape") return std::vector<TensorData>{shape_of(node, graph.value(node.inputs[0]).shape)};
  if (!options.evaluator) return std::nullopt;
  size_t input_bytes = 0, output_bytes = 0;
  for (ValueId id : node.inputs) {
    if (id == kNoValue) continue;
    if (!graph.value(id).is_constant()) return std::nullopt;
    input_bytes += graph.value(id).constant->size();
  }
  for (ValueId id : node.outputs) output_bytes += byte_size(graph.value(id).shape, graph.value(id).dtype);
  if (output_bytes > std::max(input_bytes, options.max_folded_bytes)) return std::nullopt;
  std::vector<TensorData> outputs;
  try {
    outputs = options.evaluator->evaluate(graph, node);
  } catch (const Error&) {
    return std::nullopt;  // no kernel for it: the runtime meets the node as it is
  }
  check(outputs.size() == node.outputs.size(),
        node.label() + ": the evaluator returned " + std::to_string(outputs.size()) + " outputs, expected " +
            std::to_string(node.outputs.size()));
  for (size_t i = 0; i < outputs.size(); ++i) {
    const Value& v = graph.value(node.outputs[i]);
    check(outputs[i].size() == byte_size(v.shape, v.dtype),
          node.label() + ": the evaluator returned " + std::to_string(outputs[i].size()) + " bytes for output '" +
              v.name + "', which needs " + std::to_string(byte_size(v.shape, v.dtype)));
  }
  return outputs;
}

}  // namespace

int fold_constants(Graph& graph, const PassOptions& options) {
  validate(graph);
  std::vector<size_t> folded;
  for (size_t n : topological_order(graph)) {
    const Node& node = graph.nodes[n];
    InferContext ctx(graph, node);
    OpRegistry::global().find(node.op)->infer(ctx);
    for (size_t i = 0; i < node.outputs.size(); ++i) {
      Value& out = graph.value(node.outputs[i]);
      out.dtype = ctx.outputs()[i].first;
      out.shape = ctx.outputs()[i].second;
    }
    std::optional<std::vector<TensorData>> outputs = fold(graph, node, options);
    if (!outputs) continue;
    // The outputs become constants now, so the nodes after this one infer against them.
    for (size_t i = 0; i < node.outputs.size(); ++i) graph.value(node.outputs[i]).constant = std::move((*outputs)[i]);
    folded.push_back(n);
  }
  passes::replace_nodes(graph, folded, {});
  passes::drop_unused_values(graph);
  return static_cast<int>(folded.size());
}

}  // namespace omni::graph
