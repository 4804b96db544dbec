// The precision each node of a session is prepared at.
//
// Unless SessionOptions::precision is set, each node's own (graph::Node::precision, from the
// model file: what omni-convert --precision chose). When it is set, every node takes it,
// except (SessionOptions::float32_heads) the output heads (omni/graph/output_heads.h): the
// layers from which a graph output is reached through no other layer. They
// stay float32, since their rounding goes straight into the outputs with nothing after them
// to average it out: on the policy at 3x240x320 with Gemm and MatMul in bf16, the action head
// alone moved the largest action error from 0.0107 to 0.0094 (the bound: 1e-2 x max(1, max
// |reference|) = 0.0100), at no measurable cost in time. The converter's plans keep them
// float32 the same way.
#pragma once

#include <optional>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/precision.h"

namespace omni {

// One precision per node, indexed like graph.nodes: each node's own where `precision` is
// unset, else `precision` (heads float32 where float32_heads).
std::vector<kernels::Precision> node_precisions(const graph::Graph& graph, std::optional<kernels::Precision> precision,
                                                bool float32_heads);

}  // namespace omni
