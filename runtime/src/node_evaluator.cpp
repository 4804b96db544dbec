#include "omni/node_evaluator.h"

#include <map>

#include "omni/error.h"
#include "omni/graph/graph.h"
#include "omni/omni.h"

namespace omni {

std::vector<graph::TensorData> ReferenceNodeEvaluator::evaluate(const graph::Graph& graph, const graph::Node& node) const {
  graph::Graph one;
  graph::Node copy = node;
  std::map<graph::ValueId, graph::ValueId> constant_of;  // a value read twice is one constant
  for (graph::ValueId& id : copy.inputs) {
    if (id == graph::kNoValue) continue;
    auto [it, inserted] = constant_of.emplace(id, graph::kNoValue);
    if (inserted) {
      const graph::Value& v = graph.value(id);
      check(v.is_constant(), node.label() + ": input '" + v.name + "' is not a constant, the node cannot be folded");
      it->second = one.add_constant(v.name, v.dtype, v.shape, *v.constant);  // shares the bytes
    }
    id = it->second;
  }
  for (graph::ValueId& id : copy.outputs) {
    const graph::Value& v = graph.value(id);
    id = one.add_value(v.name, v.dtype, v.shape);
    one.outputs.push_back(id);
  }
  one.nodes.push_back(std::move(copy));

  SessionOptions options;
  options.kernels = KernelChoice::kReference;
  Session session = Session::from_graph(std::move(one), options);
  session.run();
  std::vector<graph::TensorData> outputs;
  for (size_t i = 0; i < session.num_outputs(); ++i) {
    const TensorView out = session.output(i);
    outputs.push_back(graph::TensorData::copy_bytes(static_cast<const std::byte*>(out.data()), out.bytes()));
  }
  return outputs;
}

}  // namespace omni
