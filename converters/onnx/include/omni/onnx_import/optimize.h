// The hook between conversion and writing: omni-convert calls optimize() on the converted
// graph unless --no-optimize is given. The graph passes (graph/passes/) plug in here.
#pragma once

#include <string>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::onnx_import {

// Runs the graph passes (graph/passes.h, constant folding through the reference kernels)
// over `graph` in place and returns the passes that changed it, in the order they fired. The result must compute what the input computed;
// the graph is left shape-inferred and valid. Each entry reads "pass_name xN" (N rewrites).
std::vector<std::string> optimize(graph::Graph& graph);

}  // namespace omni::onnx_import
