// The hook between conversion and writing: omni-convert calls optimize() on the converted
// graph unless --no-optimize is given. The graph passes (graph/passes/) plug in here.
#pragma once

#include <string>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::onnx_import {

// Runs the graph passes over `graph` in place and returns the names of the passes that
// changed it, in the order they fired. The result must compute what the input computed;
// the graph is left shape-inferred and valid. No passes exist yet: returns an empty list.
std::vector<std::string> optimize(graph::Graph& graph);

}  // namespace omni::onnx_import
