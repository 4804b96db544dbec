// The evaluator that constant folding (graph/passes) runs nodes with: each node whose inputs
// are all constants becomes a one-node graph of those constants, run once through a Session
// on the reference kernels. Hand it to the passes:
//
//   omni::ReferenceNodeEvaluator evaluator;
//   omni::graph::PassOptions options;
//   options.evaluator = &evaluator;
//   omni::graph::optimize(graph, options);
#pragma once

#include <vector>

#include "omni/graph/passes.h"

namespace omni {

class ReferenceNodeEvaluator final : public graph::NodeEvaluator {
 public:
  // The node's outputs, computed by the reference kernels. Throws omni::Error if an input is
  // not a constant or the node cannot be prepared or run (e.g. no kernel implements it).
  std::vector<graph::TensorData> evaluate(const graph::Graph& graph, const graph::Node& node) const override;
};

}  // namespace omni
