#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::remove_identity;

TEST(RemoveIdentity, IdentityBetweenNodesIsBypassed) {
  GraphMaker m;
  const ValueId r = m.node("Relu", {m.input("x", {2, 3})}, "r");
  m.output(m.node("Sigmoid", {m.node("Identity", {r}, "id")}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 1);
  EXPECT_EQ(op_list(g), "Relu Sigmoid");
  EXPECT_EQ(g.nodes[1].inputs[0], g.find_value("r"));
  EXPECT_TRUE(same_results(before, g));
}

// The exporter deduplicates shared parameters through Identity nodes on initializers.
TEST(RemoveIdentity, IdentityOfSharedInitializer) {
  GraphMaker m;
  const ValueId bias = m.constant("m.out_proj.bias", {3}, {1, 2, 3});
  const ValueId alias = m.node("Identity", {bias}, "onnx::Add_122");
  m.output(m.node("Add", {alias, m.input("x", {2, 3})}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 1);
  EXPECT_EQ(op_list(g), "Add");
  EXPECT_EQ(g.nodes[0].inputs[0], g.find_value("m.out_proj.bias"));
  EXPECT_TRUE(same_results(before, g));
}

TEST(RemoveIdentity, GraphOutputKeepsItsNameThroughTheProducer) {
  GraphMaker m;
  const ValueId r = m.node("Relu", {m.input("x", {4})}, "r");
  m.output(m.node("Sigmoid", {r}, "side"));
  m.output(m.node("Identity", {r}, "out"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 1);
  EXPECT_EQ(op_list(g), "Relu Sigmoid");
  EXPECT_EQ(g.value(g.nodes[0].outputs[0]).name, "out");  // Relu now writes the output
  EXPECT_EQ(g.find_value("r"), graph::kNoValue);
  EXPECT_EQ(g.value(g.outputs[1]).name, "out");
  EXPECT_TRUE(same_results(before, g));
}

TEST(RemoveIdentity, ConstantThroughIdentityToOutputBecomesTheOutput) {
  GraphMaker m;
  m.input("x", {1});
  m.output(m.node("Identity", {m.constant("c", {2}, {5, 6})}, "out"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 1);
  EXPECT_TRUE(g.nodes.empty());
  EXPECT_TRUE(g.value(g.outputs[0]).is_constant());
  EXPECT_TRUE(same_results(before, g));
}

TEST(RemoveIdentity, StaysWhereNamesCannotBeKept) {
  GraphMaker m;
  const ValueId x = m.input("x", {2});
  m.output(m.node("Identity", {x}, "copy_of_input"));
  const ValueId r = m.node("Relu", {x}, "r");
  m.output(r);
  m.output(m.node("Identity", {r}, "copy_of_output"));
  Graph g = m.build();
  EXPECT_EQ(remove_identity(g), 0);
  EXPECT_EQ(op_list(g), "Identity Relu Identity");
}

TEST(RemoveIdentity, InferenceDropoutGoesUnlessItsMaskIsRead) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 2});
  const ValueId d = m.node("Dropout", {x, m.scalar("ratio", 0.1f)}, "d");
  m.output(m.node("Relu", {d}, "y"));
  const ValueId kept = m.graph.add_value("kept", DType::kFloat32, {});
  const ValueId mask = m.graph.add_value("mask", DType::kBool, {});
  m.graph.add_node("Dropout", {x}, {kept, mask}, {}, "with_mask");
  m.output(m.node("Sigmoid", {kept}, "z"));
  m.output(mask);
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 1);
  EXPECT_EQ(op_list(g), "Relu Dropout Sigmoid");
  EXPECT_EQ(g.find_value("ratio"), graph::kNoValue);
  EXPECT_TRUE(same_results(before, g));
}

// baddbmm's `scores * 1.0 + mask * 1.0` in nn.MultiheadAttention with an attn_mask.
TEST(RemoveIdentity, MulAndDivByOnes) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3});
  const ValueId a = m.node("Mul", {x, m.scalar("beta", 1.0f)}, "a");
  const ValueId b = m.node("Mul", {m.constant("ones", {3}, {1, 1, 1}), a}, "b");
  m.output(m.node("Relu", {m.node("Div", {b, m.scalar("one", 1.0f)}, "c")}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(remove_identity(g), 3);
  EXPECT_EQ(op_list(g), "Relu");
  EXPECT_TRUE(same_results(before, g));
}

TEST(RemoveIdentity, ArithmeticThatChangesSomethingStays) {
  GraphMaker m;
  const ValueId x = m.input("x", {3});
  m.output(m.node("Mul", {x, m.constant("grows", {2, 3}, {1, 1, 1, 1, 1, 1})}, "broadcast"));
  m.output(m.node("Div", {m.scalar("one", 1.0f), x}, "reciprocal"));
  m.output(m.node("Mul", {x, m.scalar("almost", 1.0000001f)}, "scaled"));
  m.output(m.node("Relu", {m.node("Add", {x, m.scalar("zero", 0.0f)}, "plus_zero")}, "r"));  // -0 + 0 = +0
  Graph g = m.build();
  EXPECT_EQ(remove_identity(g), 0);
  EXPECT_EQ(g.nodes.size(), 5u);
}

}  // namespace
}  // namespace omni::testing
