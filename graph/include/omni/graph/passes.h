// Graph optimization passes: rewrites of a graph::Graph that keep every graph output's name
// and value (up to float rounding) while removing work. The converter runs them all:
//
//   omni::ReferenceNodeEvaluator evaluator;            // runtime/include/omni/node_evaluator.h
//   omni::graph::PassOptions options;
//   options.evaluator = &evaluator;                     // null: fold only what needs no kernel
//   for (const auto& r : omni::graph::optimize(graph, options))
//     if (r.rewrites) std::printf("%s: %d\n", r.name.c_str(), r.rewrites);
//
// optimize() runs the passes below in a fixed order, repeatedly, until one whole round
// rewrites nothing; it leaves the graph valid and shape-inferred. It accepts a graph straight
// from the converter whose shapes are not inferred yet, even one where a Reshape's shape
// comes from a Shape/Gather/Concat chain: constant folding infers shapes node by node and
// folds as it goes, so such a shape is a constant by the time its Reshape is inferred.
//
// Every fusion matches strictly: it fires only when each intermediate value of the pattern
// has exactly the uses the pattern makes of it (none outside it, and it is no graph output),
// and the attributes and constants are the ones the pattern means (a Pow exponent of 2, a
// Softmax over the last axis, ...). Otherwise the graph stays as it is. The fused node writes
// the pattern's last value, so graph-output names never change.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph {

// Executes one node whose inputs are all constants. Constant folding needs kernels, which
// graph/ must not depend on: the runtime implements this (omni::ReferenceNodeEvaluator).
class NodeEvaluator {
 public:
  virtual ~NodeEvaluator() = default;
  // The node's outputs, one TensorData per output, each holding byte_size(shape, dtype) of
  // that output's (already inferred) dtype and shape. Throws omni::Error if it cannot.
  virtual std::vector<TensorData> evaluate(const Graph& graph, const Node& node) const = 0;
};

struct PassOptions {
  // Executes all-constant nodes for constant folding; null folds only what needs no kernel
  // (Shape of a statically shaped value, Constant nodes).
  const NodeEvaluator* evaluator = nullptr;
  // A node is folded only if its outputs take at most max(the bytes of its inputs, this):
  // folding a weight Transpose is free, folding a huge ConstantOfShape would bloat the file.
  size_t max_folded_bytes = size_t{1} << 20;
  // Names of passes (as in PassResult::name) that optimize() skips.
  std::vector<std::string> disabled;
  // Rounds of the whole pass list at most; optimize() stops earlier at a fixed point.
  int max_rounds = 16;
};

struct PassResult {
  std::string name;  // the pass, e.g. "fuse_conv_batch_norm"
  int rewrites = 0;  // rewrites it made, summed over all rounds
};

// Runs every pass (in the order of pass_names()) to a fixed point; one result per pass, in
// that order, including those that rewrote nothing. Throws omni::Error for an invalid graph.
std::vector<PassResult> optimize(Graph& graph, const PassOptions& options = {});

// The passes optimize() runs, in its order.
std::vector<std::string> pass_names();

// The passes one by one (for tests, and for tools that want a subset). Each returns the number
// of rewrites it made. All but fold_constants expect a shape-inferred graph (infer_shapes, or
// fold_constants, which infers shapes itself); all drop values left unused by their rewrites.

// "fold_constants": infers shapes in topological order and replaces each node whose inputs
// are all constants by constant outputs (through options.evaluator), each Shape node by the
// constant shape of its input, each Constant node by its value.
int fold_constants(Graph& graph, const PassOptions& options = {});

// "eliminate_dead_nodes": removes nodes none of whose outputs reaches a graph output, and
// constants and values nothing uses any more. Graph inputs stay, used or not.
int eliminate_dead_nodes(Graph& graph);

// "remove_identity": bypasses Identity, inference Dropout (when its mask output is unused),
// and Mul / Div by a constant of all ones that changes neither shape nor dtype. If the
// bypassed output is a graph output, the producer of the input is made to write it instead
// (or it becomes the constant), so the graph output keeps its name; where neither is possible
// (the input is a graph input or another graph output) the node stays.
int remove_identity(Graph& graph);

// "fuse_reshape_chain": a Reshape/Flatten/Squeeze/Unsqueeze whose output shape equals its
// input's is bypassed (as remove_identity does); one whose input comes from another such op
// reads that op's input instead, as a Reshape to its own output shape.
int fuse_reshape_chain(Graph& graph);

// "fuse_conv_batch_norm": Conv -> BatchNormalization (inference, constant W, optional
// constant B, constant scale/bias/mean/var) becomes one Conv with the BN folded into new
// constant weights and bias (computed in double).
int fuse_conv_batch_norm(Graph& graph);

// "fuse_conv_activation": Conv -> [Add(residual of the Conv output's exact shape)] -> [Relu]
// (at least one of the two) becomes one FusedConv (graph/ops/fused_conv.cpp).
int fuse_conv_activation(Graph& graph);

// "fuse_layer_norm": the opset<17 decomposition ReduceMean, Sub, Pow(2), ReduceMean,
// Add(eps), Sqrt, Div, [Mul(gamma), [Add(beta)]] over a suffix of the axes becomes
// LayerNormalization (Scale = ones where there is no Mul).
int fuse_layer_norm(Graph& graph);

// "fuse_gelu": x * 0.5 * (1 + erf(x / sqrt(2))), in the association and operand orders
// exporters emit (x / sqrt2 or x * (1/sqrt2); (x * a) * 0.5, (x * 0.5) * a or (a * 0.5) * x),
// becomes Gelu (graph/ops/gelu.cpp).
int fuse_gelu(Graph& graph);

// "fuse_attention": scaled-dot-product attention as torch.nn.MultiheadAttention exports it:
// Reshape [L, N*H, d] + Transpose [1,0,2] of Q, Reshape + Transpose [1,2,0] of K, Reshape +
// Transpose [1,0,2] of V, MatMul(Q, K^T) with an optional scalar Mul/Div scale on Q and/or on
// the scores, an optional Add of a mask, Softmax over the last axis, MatMul with V, Transpose
// [1,0,2] back; becomes Attention (graph/ops/attention.cpp) on the un-split [L, N, E] Q/K/V,
// followed by a Reshape to the [L, N*H, d] the pattern's consumers read.
int fuse_attention(Graph& graph);

// "fuse_matmul_add": MatMul(A, B) + C with B a constant matrix becomes Gemm(A, B, C) where
// A is a matrix and C broadcasts to [M, N]. For A of rank > 2 (transformer activations
// [L, N, K]) with a bias C of N elements it becomes Reshape(A, [L*N, K]) -> Gemm -> Reshape
// back: Gemm keeps one kernel for every linear layer; the Reshapes move no data in meaning
// (chains of them collapse through fuse_reshape_chain).
int fuse_matmul_add(Graph& graph);

// "fuse_add_relu": Add -> Relu on float32 becomes AddRelu (graph/ops/add_relu.cpp).
int fuse_add_relu(Graph& graph);

// "deduplicate_constants": constants of equal dtype, shape and bytes become one value (the
// first), so a weight shared in the source model, or copied per use by a pass, is stored
// once. Graph outputs keep their own. Returns the copies merged.
int deduplicate_constants(Graph& graph);

}  // namespace omni::graph
