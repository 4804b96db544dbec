#include "omni/onnx_import/optimize.h"

#include "omni/graph/passes.h"
#include "omni/node_evaluator.h"

namespace omni::onnx_import {

std::vector<std::string> optimize(graph::Graph& graph) {
  const ReferenceNodeEvaluator evaluator;
  graph::PassOptions options;
  options.evaluator = &evaluator;
  std::vector<std::string> fired;
  for (const graph::PassResult& r : graph::optimize(graph, options)) {
    if (r.rewrites > 0) fired.push_back(r.name + " x" + std::to_string(r.rewrites));
  }
  return fired;
}

}  // namespace omni::onnx_import
