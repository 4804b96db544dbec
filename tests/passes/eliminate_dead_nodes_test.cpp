#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::eliminate_dead_nodes;

TEST(EliminateDeadNodes, RemovesBranchesAndConstantsNothingReads) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3});
  m.output(m.node("Relu", {x}, "y"));
  const ValueId unused = m.node("Sigmoid", {x}, "unused");
  m.node("Mul", {unused, m.constant("only_dead_reads_me", {3}, {1, 2, 3})}, "also_unused");
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(eliminate_dead_nodes(g), 3);  // two nodes, one constant
  EXPECT_EQ(op_list(g), "Relu");
  EXPECT_EQ(g.find_value("only_dead_reads_me"), graph::kNoValue);
  EXPECT_EQ(g.find_value("unused"), graph::kNoValue);
  EXPECT_TRUE(same_results(before, g));
}

// MultiheadAttention with need_weights=True computes the head-averaged weights; when the model
// does not return them, the branch is dead and the Softmax is left with one consumer.
TEST(EliminateDeadNodes, UnreturnedAttentionWeightsGo) {
  GraphMaker m;
  const ValueId s = m.input("scores", {4, 3, 3});
  const ValueId p = m.node("Softmax", {s}, "p", {{"axis", int64_t{-1}}});
  m.output(m.node("MatMul", {p, m.input("v", {4, 3, 2})}, "context"));
  const ValueId w = m.node("Reshape", {p, m.dims("w_shape", {2, 2, 3, 3})}, "weights_4d");
  m.node("ReduceMean", {w}, "weights", {{"axes", std::vector<int64_t>{1}}, {"keepdims", int64_t{0}}});
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(eliminate_dead_nodes(g), 3);  // Reshape, ReduceMean, the shape constant
  EXPECT_EQ(op_list(g), "Softmax MatMul");
  EXPECT_TRUE(same_results(before, g));
}

TEST(EliminateDeadNodes, KeepsNodesWithOneUsedOutputAndUnusedInputs) {
  GraphMaker m;
  const ValueId x = m.input("x", {4, 2});
  m.input("not_read", {3});
  const ValueId a = m.graph.add_value("a", DType::kFloat32, {});
  const ValueId b = m.graph.add_value("b", DType::kFloat32, {});
  m.graph.add_node("Split", {x}, {a, b}, {{"axis", int64_t{0}}}, "split");
  m.output(m.node("Relu", {b}, "y"));
  Graph g = m.build();
  EXPECT_EQ(eliminate_dead_nodes(g), 0);
  EXPECT_EQ(op_list(g), "Split Relu");
  EXPECT_EQ(g.inputs.size(), 2u);  // the caller still feeds it
}

TEST(EliminateDeadNodes, LiveGraphUnchanged) {
  GraphMaker m;
  const ValueId x = m.input("x", {2});
  m.output(m.node("Add", {m.node("Relu", {x}, "r"), m.constant("c", {2}, {1, 2})}, "y"));
  Graph g = m.build();
  const size_t values = g.values.size();
  EXPECT_EQ(eliminate_dead_nodes(g), 0);
  EXPECT_EQ(op_list(g), "Relu Add");
  EXPECT_EQ(g.values.size(), values);
}

}  // namespace
}  // namespace omni::testing
