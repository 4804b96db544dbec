// The layers of a graph (the ops whose arithmetic a lower precision changes: Gemm, MatMul,
// Conv, FusedConv, LSTM, GRU) and its output heads: the layers from which a graph output is
// reached through no other layer. Lowering a precision keeps the heads float32, since their
// rounding goes straight into the outputs with nothing after them to average it out
// (runtime/src/precision_plan.h, omni-convert --precision).
#pragma once

#include <string_view>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph {

bool is_layer(std::string_view op);

// Whether each node (indexed like graph.nodes) is an output head.
std::vector<bool> output_heads(const Graph& graph);

}  // namespace omni::graph
