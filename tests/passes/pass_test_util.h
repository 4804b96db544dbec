// What the pass tests share: a small builder for graphs in the shapes exporters emit, and a
// check that a pass preserves results: run the graph before and after on the same random
// inputs (reference kernels) and compare every graph output by name.
//
//   GraphMaker m;
//   ValueId x = m.input("x", {2, 8});
//   ValueId y = m.node("Relu", {x}, "y");
//   m.output(y);
//   Graph before = m.build(), after = before;
//   EXPECT_EQ(fuse_add_relu(after), 0);
//   EXPECT_TRUE(same_results(before, after));
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "omni/graph/graph.h"
#include "omni/graph/passes.h"
#include "omni/node_evaluator.h"
#include "omni/omni.h"
#include "op_test.h"

namespace omni::testing {

using graph::Graph;
using graph::ValueId;

class GraphMaker {
 public:
  Graph graph;

  ValueId input(const std::string& name, Shape shape, DType dtype = DType::kFloat32) {
    return graph.add_input(name, dtype, std::move(shape));
  }
  ValueId constant(const std::string& name, Shape shape, const std::vector<float>& values) {
    return graph.add_constant<float>(name, std::move(shape), std::span<const float>(values));
  }
  ValueId constant_i64(const std::string& name, Shape shape, const std::vector<int64_t>& values) {
    return graph.add_constant<int64_t>(name, std::move(shape), std::span<const int64_t>(values));
  }
  // A rank-0 float constant, as the exporter writes Constant nodes of one number.
  ValueId scalar(const std::string& name, float value) { return constant(name, {}, {value}); }
  // A 1-D int64 constant, e.g. a Reshape's shape.
  ValueId dims(const std::string& name, const std::vector<int64_t>& values) {
    return constant_i64(name, {static_cast<int64_t>(values.size())}, values);
  }
  ValueId random_constant(const std::string& name, Shape shape, uint32_t seed, float lo = -1.0f, float hi = 1.0f) {
    const int64_t n = graph::numel(shape);
    return constant(name, std::move(shape), random_floats(static_cast<size_t>(n), seed, lo, hi));
  }
  // A node with one output, named `out` (the node too).
  ValueId node(const std::string& op, std::vector<ValueId> inputs, const std::string& out, graph::Attributes attrs = {}) {
    const ValueId y = graph.add_value(out, DType::kFloat32, {});
    graph.add_node(op, std::move(inputs), {y}, std::move(attrs), out);
    return y;
  }
  void output(ValueId id) { graph.outputs.push_back(id); }
  // The graph, shape-inferred.
  Graph build() {
    graph::infer_shapes(graph);
    return graph;
  }
};

inline int count_ops(const Graph& graph, const std::string& op) {
  int n = 0;
  for (const graph::Node& node : graph.nodes) n += node.op == op;
  return n;
}

// "Conv FusedConv Relu": the node ops in stored order, for failure messages and exact checks.
inline std::string op_list(const Graph& graph) {
  std::string s;
  for (const graph::Node& node : graph.nodes) s += (s.empty() ? "" : " ") + node.op;
  return s;
}

struct GraphRun {
  std::vector<std::string> names;
  std::vector<DType> dtypes;
  std::vector<Shape> shapes;
  std::vector<std::vector<uint8_t>> bytes;

  std::vector<float> floats(size_t i) const {
    std::vector<float> v(bytes[i].size() / sizeof(float));
    if (!v.empty()) std::memcpy(v.data(), bytes[i].data(), bytes[i].size());
    return v;
  }
};

// Runs the graph on reference kernels; float inputs get uniform values in [lo, hi) that
// depend only on the input's name and `seed` (so two graphs get the same inputs), others zeros.
inline GraphRun run_graph(const Graph& graph, uint32_t seed, float lo = -2.0f, float hi = 2.0f) {
  Session session = Session::from_graph(graph, OpTest::reference_options());
  for (size_t i = 0; i < session.num_inputs(); ++i) {
    const TensorView in = session.input(i);
    if (in.dtype() != DType::kFloat32) {
      std::memset(in.data(), 0, in.bytes());
      continue;
    }
    const uint32_t salt = static_cast<uint32_t>(std::hash<std::string_view>{}(in.name()));
    const std::vector<float> values = random_floats(in.numel(), seed * 7919u + salt, lo, hi);
    std::memcpy(in.data(), values.data(), in.bytes());
  }
  session.run();
  GraphRun run;
  for (size_t i = 0; i < session.num_outputs(); ++i) {
    const TensorView out = session.output(i);
    run.names.emplace_back(out.name());
    run.dtypes.push_back(out.dtype());
    run.shapes.emplace_back(out.shape().begin(), out.shape().end());
    const auto* p = static_cast<const uint8_t*>(out.data());
    run.bytes.emplace_back(p, p + out.bytes());
  }
  return run;
}

// Whether `after` computes what `before` does: the same output names, dtypes and shapes, and
// values within atol + rtol * |expected| (exact for non-float outputs), on a few random inputs.
inline ::testing::AssertionResult same_results(const Graph& before, const Graph& after, float rtol = 1e-5f,
                                               float atol = 1e-6f, int trials = 3) {
  for (int t = 0; t < trials; ++t) {
    const GraphRun expected = run_graph(before, static_cast<uint32_t>(t + 1));
    const GraphRun actual = run_graph(after, static_cast<uint32_t>(t + 1));
    if (actual.names != expected.names) return ::testing::AssertionFailure() << "the graph outputs differ";
    for (size_t i = 0; i < expected.names.size(); ++i) {
      const std::string& name = expected.names[i];
      if (actual.dtypes[i] != expected.dtypes[i] || actual.shapes[i] != expected.shapes[i]) {
        return ::testing::AssertionFailure() << "output '" << name << "' changed its type: " << graph::to_string(actual.shapes[i])
                                             << " vs " << graph::to_string(expected.shapes[i]);
      }
      if (expected.dtypes[i] != DType::kFloat32) {
        if (actual.bytes[i] != expected.bytes[i]) return ::testing::AssertionFailure() << "output '" << name << "' differs";
        continue;
      }
      ::testing::AssertionResult close = all_close(actual.floats(i), expected.floats(i), atol, rtol);
      if (!close) return ::testing::AssertionFailure() << "output '" << name << "', trial " << t << ": " << close.message();
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace omni::testing
