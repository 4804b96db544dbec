// The precision each node of a session is prepared at (SessionOptions::precision).
//
// Every node takes the session's precision, except (SessionOptions::float32_heads) the output
// heads: the layers (Gemm, MatMul, Conv, FusedConv, LSTM, GRU) from which a graph output is
// reached through no other layer. They stay float32, since their rounding goes straight into
// the outputs with nothing after them to average it out: on the policy at 3x240x320 with Gemm
// and MatMul in bf16, the action head alone moved the largest action error from 0.0107 to
// 0.0094 (the bound: 1e-2 x max(1, max |reference|) = 0.0100), at no measurable cost in time.
#pragma once

#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/precision.h"

namespace omni {

// One precision per node, indexed like graph.nodes (heads float32 where float32_heads).
std::vector<kernels::Precision> node_precisions(const graph::Graph& graph, kernels::Precision precision,
                                                bool float32_heads);

}  // namespace omni
