// The optimized kernels make no heap allocation in run() after the first run, on every ISA
// of this CPU and for 1 and 2 threads: a small network of every kind of optimized node is run
// while every allocation function of the process is counted (tests/support/allocation_counter.h).
#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "omni/graph/graph.h"
#include "optimized_test_util.h"

namespace omni::testing {
namespace {

graph::ValueId weights(graph::Graph& g, const std::string& name, Shape shape, uint32_t seed) {
  const std::vector<float> v = random_floats(static_cast<size_t>(graph::numel(shape)), seed);
  return g.add_constant(name, shape, std::span<const float>(v));
}

graph::ValueId node(graph::Graph& g, const std::string& op, std::vector<graph::ValueId> inputs,
                    graph::Attributes attributes = {}) {
  const graph::ValueId out = g.add_value(op + std::to_string(g.nodes.size()), DType::kFloat32, {});
  g.add_node(op, std::move(inputs), {out}, std::move(attributes));
  return out;
}

// x [1, 3, 40, 40] -> 3x3/2 conv+relu (im2col) -> 3x3/1 conv (Winograd: 32 channels) -> 1x1
// conv with residual (1x1) -> MaxPool, AveragePool, per-channel Add, Mul, Sigmoid -> reshape to
// [8, 400] -> MatMul by a constant [400, 24] -> Gemm (transB, an int8 input_scale) with bias ->
// LayerNorm, Softmax ->
// self-attention over the 8 rows (2 heads) -> MatMul by itself^T -> GlobalAveragePool.
graph::Graph network() {
  graph::Graph g;
  const graph::ValueId x = g.add_input("x", DType::kFloat32, {1, 3, 40, 40});
  using Ints = std::vector<int64_t>;
  const graph::ValueId c1 =
      node(g, "FusedConv", {x, weights(g, "w1", {32, 3, 3, 3}, 1), weights(g, "b1", {32}, 2)},
           {{"strides", Ints{2, 2}}, {"pads", Ints{1, 1, 1, 1}}, {"activation", std::string("Relu")}});
  const graph::ValueId c2 =
      node(g, "FusedConv", {c1, weights(g, "w2", {32, 32, 3, 3}, 3), weights(g, "b2", {32}, 4)}, {{"pads", Ints{1, 1, 1, 1}}});
  const graph::ValueId c3 = node(g, "FusedConv", {c2, weights(g, "w3", {32, 32, 1, 1}, 5), graph::kNoValue, c1});
  const graph::ValueId p1 = node(g, "MaxPool", {c3}, {{"kernel_shape", Ints{3, 3}}, {"pads", Ints{1, 1, 1, 1}}});
  const graph::ValueId p2 = node(g, "AveragePool", {p1}, {{"kernel_shape", Ints{2, 2}}, {"strides", Ints{2, 2}}});
  const graph::ValueId biased = node(g, "Add", {p2, weights(g, "bias", {1, 32, 1, 1}, 6)});
  const graph::ValueId gated = node(g, "Mul", {biased, node(g, "Sigmoid", {biased})});
  const std::vector<int64_t> shape = {8, 400};
  const graph::ValueId flat = node(g, "Reshape", {gated, g.add_constant("shape", {2}, std::span<const int64_t>(shape))});
  const graph::ValueId m1 = node(g, "MatMul", {flat, weights(g, "w4", {400, 24}, 7)});
  const graph::ValueId m2 = node(g, "Gemm", {m1, weights(g, "w5", {16, 24}, 8), weights(g, "b5", {16}, 9)},
                                 {{"transB", int64_t{1}}, {"input_scale", 0.05f}});
  const graph::ValueId normed = node(g, "LayerNormalization", {m2, weights(g, "scale", {16}, 10)});
  const graph::ValueId soft = node(g, "Softmax", {normed});
  const std::vector<int64_t> seq_shape = {8, 1, 16};
  const graph::ValueId seq = node(g, "Reshape", {soft, g.add_constant("seq_shape", {3}, std::span<const int64_t>(seq_shape))});
  const graph::ValueId att = node(g, "Attention", {seq, seq, seq}, {{"num_heads", int64_t{2}}});
  const std::vector<int64_t> rows_shape = {8, 16};
  const graph::ValueId rows = node(g, "Reshape", {att, g.add_constant("rows_shape", {2}, std::span<const int64_t>(rows_shape))});
  const graph::ValueId square = node(g, "MatMul", {rows, node(g, "Transpose", {rows})});
  const std::vector<int64_t> image_shape = {1, 1, 8, 8};
  const graph::ValueId image = node(g, "Reshape", {square, g.add_constant("image_shape", {4}, std::span<const int64_t>(image_shape))});
  g.outputs = {node(g, "GlobalAveragePool", {image})};
  return g;
}

// x [1, 8, 20, 20] -> 3x3/2 conv (im2col) -> 1x1 conv (1x1), 64 filters each, with int8
// input_scales: the convolutions' int8 kernels (network()'s have fewer filters than they take).
graph::Graph int8_convs() {
  graph::Graph g;
  const graph::ValueId x = g.add_input("x", DType::kFloat32, {1, 8, 20, 20});
  using Ints = std::vector<int64_t>;
  const graph::ValueId c1 = node(g, "FusedConv", {x, weights(g, "w1", {64, 8, 3, 3}, 1), weights(g, "b1", {64}, 2)},
                                 {{"strides", Ints{2, 2}},
                                  {"pads", Ints{1, 1, 1, 1}},
                                  {"activation", std::string("Relu")},
                                  {"input_scale", 0.01f}});
  g.outputs = {node(g, "Conv", {c1, weights(g, "w2", {64, 64, 1, 1}, 3)}, {{"input_scale", 0.02f}})};
  return g;
}

// Of network(), or with `convs` of int8_convs().
long allocations_during_second_run(int threads, kernels::Precision precision = kernels::Precision::kFloat32,
                                   bool convs = false) {
  Session s = Session::from_graph(convs ? int8_convs() : network(), fastest(threads, precision));
  bool winograd = false, bf16 = false, int8 = false;
  for (const StepInfo& step : s.steps()) {
    if (step.node.find("Reshape") == std::string::npos && step.node.find("Transpose") == std::string::npos) {
      EXPECT_NE(step.kernel, "ref") << step.node;
    }
    winograd |= step.kernel.find("winograd") != std::string::npos;
    bf16 |= step.kernel.find("bf16") != std::string::npos;
    int8 |= step.kernel.find("qs8") != std::string::npos;
  }
  EXPECT_EQ(winograd, !convs);
#if defined(__x86_64__)
  EXPECT_EQ(bf16, precision == kernels::Precision::kBf16);
#endif
  EXPECT_EQ(int8, precision == kernels::Precision::kInt8 && kernels::active_isa() == Isa::kAvx512 &&
                      kernels::cpu_features().avx512_vnni);
  s.run();
  return count_allocations([&] { s.run(); });
}

TEST(OptimizedKernelsAllocation, RunAllocatesNothingAfterTheFirstRun) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string(kernels::isa_name(isa)));
    EXPECT_EQ(allocations_during_second_run(1), 0);
    EXPECT_EQ(allocations_during_second_run(2), 0);
    EXPECT_EQ(allocations_during_second_run(1, kernels::Precision::kBf16), 0);
    EXPECT_EQ(allocations_during_second_run(2, kernels::Precision::kBf16), 0);
    EXPECT_EQ(allocations_during_second_run(1, kernels::Precision::kInt8), 0);
    EXPECT_EQ(allocations_during_second_run(2, kernels::Precision::kInt8), 0);
    EXPECT_EQ(allocations_during_second_run(1, kernels::Precision::kInt8, true), 0);
    EXPECT_EQ(allocations_during_second_run(2, kernels::Precision::kInt8, true), 0);
  }
}

}  // namespace
}  // namespace omni::testing
