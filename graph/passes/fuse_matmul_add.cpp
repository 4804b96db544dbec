// MatMul(A, B) + C with B a constant matrix becomes Gemm(A, B, C) (alpha = beta = 1).
// Gemm's own semantics hold only for a matrix A and a C that broadcasts to [M, N]; for the
// rank-3 activations of transformers ([L, N, K] x [K, F] + bias[F]) the batch dims are folded
// into M by a Reshape before the Gemm and unfolded by one after: one kernel (with prepacked
// weights) serves every linear layer, and the Reshapes only rename the bytes.
#include <algorithm>

#include "omni/graph/passes.h"
#include "pass_util.h"

namespace omni::graph {
namespace {

using passes::GraphIndex;

// Whether `c` broadcasts unidirectionally to `target` (numpy rules, c's dims 1 or equal).
bool broadcasts_to(const Shape& c, const Shape& target) {
  if (c.size() > target.size()) return false;
  for (size_t i = 0; i < c.size(); ++i) {
    const int64_t t = target[i + target.size() - c.size()];
    if (c[i] != t && c[i] != 1) return false;
  }
  return true;
}

bool fuse_at(Graph& graph, const GraphIndex& index, size_t n, size_t matmul_slot) {
  const Node& add = graph.nodes[n];
  const ValueId product = add.inputs[matmul_slot];
  const ValueId c = add.inputs[1 - matmul_slot];
  if (product == c) return false;
  const int64_t m = index.sole_producer(product, "MatMul");
  if (m == passes::kNoNode) return false;
  const Node& matmul = graph.nodes[static_cast<size_t>(m)];
  const ValueId a = matmul.inputs[0];
  const ValueId b = matmul.inputs[1];
  const Value& bv = graph.value(b);
  if (!bv.is_constant() || bv.dtype != DType::kFloat32 || bv.shape.size() != 2) return false;
  const Shape a_shape = graph.value(a).shape;
  const Shape y_shape = graph.value(product).shape;
  const Shape c_shape = graph.value(c).shape;
  if (a_shape.size() < 2 || graph.value(c).dtype != DType::kFloat32 || graph.value(add.outputs[0]).shape != y_shape) {
    return false;
  }
  const int64_t k = bv.shape[0];
  const int64_t cols = bv.shape[1];
  const ValueId out = add.outputs[0];
  const std::string name = matmul.name;

  if (a_shape.size() == 2) {
    if (!broadcasts_to(c_shape, y_shape)) return false;
    Node gemm{"Gemm", name, {a, b, c}, {out}, {}};
    passes::replace_nodes(graph, {static_cast<size_t>(m), n}, {std::move(gemm)});
    return true;
  }

  // Rank > 2: C must be a bias over the output columns, [..., 1, F] or a scalar.
  if (!std::all_of(c_shape.begin(), c_shape.end() - (c_shape.empty() ? 0 : 1), [](int64_t d) { return d == 1; })) {
    return false;
  }
  const int64_t c_cols = c_shape.empty() ? 1 : c_shape.back();
  if (c_cols != cols && c_cols != 1) return false;
  ValueId bias = c;
  if (c_shape.size() > 1) {
    if (!graph.value(c).is_constant()) return false;  // a Reshape of a computed bias: not worth a node
    const TensorData data = *graph.value(c).constant;  // the same bytes, as a vector
    bias = graph.add_constant(passes::fresh_name(graph, graph.value(c).name + "_1d"), DType::kFloat32, {c_cols}, data);
  }
  const int64_t rows = numel(a_shape) / k;
  const ValueId a_rows = graph.add_value(passes::fresh_name(graph, graph.value(a).name + "_rows"), DType::kFloat32, {rows, k});
  const ValueId gemm_out = graph.add_value(passes::fresh_name(graph, graph.value(out).name + "_rows"), DType::kFloat32,
                                           {rows, cols});
  const ValueId rows_shape = passes::add_shape_constant(graph, graph.value(a_rows).name + "_shape", {rows, k});
  const ValueId y_dims = passes::add_shape_constant(graph, graph.value(out).name + "_shape", y_shape);
  std::vector<Node> replacement;
  replacement.push_back(Node{"Reshape", name + "_rows", {a, rows_shape}, {a_rows}, {}});
  replacement.push_back(Node{"Gemm", name, {a_rows, b, bias}, {gemm_out}, {}});
  replacement.push_back(Node{"Reshape", name + "_unrows", {gemm_out, y_dims}, {out}, {}});
  passes::replace_nodes(graph, {static_cast<size_t>(m), n}, std::move(replacement));
  return true;
}

bool fuse(Graph& graph, const GraphIndex& index, size_t n) {
  if (graph.nodes[n].op != "Add") return false;
  return fuse_at(graph, index, n, 0) || fuse_at(graph, index, n, 1);
}

}  // namespace

int fuse_matmul_add(Graph& graph) { return passes::rewrite_until_stable(graph, fuse); }

}  // namespace omni::graph
