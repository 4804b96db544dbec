#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_conv_activation;

const graph::Attributes kSame = {{"pads", std::vector<int64_t>{1, 1, 1, 1}}};

TEST(FuseConvActivation, ConvRelu) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 3, 6, 6});
  const ValueId conv = m.node("Conv", {x, m.random_constant("w", {4, 3, 3, 3}, 1), m.random_constant("b", {4}, 2)}, "conv", kSame);
  m.output(m.node("Relu", {conv}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_activation(g), 1);
  ASSERT_EQ(op_list(g), "FusedConv");
  EXPECT_EQ(g.nodes[0].attr_string("activation", "?"), "Relu");
  EXPECT_EQ(g.nodes[0].attr_ints("pads"), (std::vector<int64_t>{1, 1, 1, 1}));
  EXPECT_EQ(g.nodes[0].inputs.size(), 3u);
  EXPECT_EQ(g.value(g.nodes[0].outputs[0]).name, "y");
  EXPECT_TRUE(same_results(before, g));
}

// torchvision's BasicBlock after the BN fold: conv-relu, conv, add(identity), relu.
TEST(FuseConvActivation, ResidualBlock) {
  GraphMaker m;
  const ValueId x = m.node("Relu", {m.input("x", {1, 4, 5, 5})}, "stem");
  const ValueId c1 = m.node("Conv", {x, m.random_constant("w1", {4, 4, 3, 3}, 3), m.random_constant("b1", {4}, 4)}, "c1", kSame);
  const ValueId r1 = m.node("Relu", {c1}, "r1");
  const ValueId c2 = m.node("Conv", {r1, m.random_constant("w2", {4, 4, 3, 3}, 5), m.random_constant("b2", {4}, 6)}, "c2", kSame);
  const ValueId sum = m.node("Add", {c2, x}, "sum");
  m.output(m.node("Relu", {sum}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_activation(g), 2);
  ASSERT_EQ(op_list(g), "Relu FusedConv FusedConv");
  EXPECT_EQ(g.nodes[2].inputs.size(), 4u);
  EXPECT_EQ(g.nodes[2].inputs[3], g.find_value("stem"));
  EXPECT_EQ(g.nodes[2].attr_string("activation", "?"), "Relu");
  EXPECT_TRUE(same_results(before, g));
}

// The downsampling block adds two convs: the first absorbs the Add and Relu, the shortcut
// conv stays and feeds it as the residual.
TEST(FuseConvActivation, DownsampleShortcutAndBiasFreeConv) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 2, 6, 6});
  const graph::Attributes stride2 = {{"strides", std::vector<int64_t>{2, 2}}};
  const ValueId main = m.node("Conv", {x, m.random_constant("w", {3, 2, 1, 1}, 7)}, "main", stride2);
  const ValueId shortcut = m.node("Conv", {x, m.random_constant("ws", {3, 2, 1, 1}, 8), m.random_constant("bs", {3}, 9)}, "down", stride2);
  m.output(m.node("Relu", {m.node("Add", {main, shortcut}, "sum")}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_activation(g), 1);
  ASSERT_EQ(op_list(g), "Conv FusedConv");
  const graph::Node& fused = g.nodes[1];
  EXPECT_EQ(fused.name, "main");
  ASSERT_EQ(fused.inputs.size(), 4u);
  EXPECT_EQ(fused.inputs[2], graph::kNoValue);  // no bias
  EXPECT_EQ(fused.inputs[3], g.find_value("down"));
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseConvActivation, ConvAddWithoutRelu) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 2, 4, 4});
  const ValueId conv = m.node("Conv", {x, m.random_constant("w", {2, 2, 3, 3}, 10)}, "conv", kSame);
  m.output(m.node("Add", {x, conv}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_activation(g), 1);
  ASSERT_EQ(op_list(g), "FusedConv");
  EXPECT_EQ(g.nodes[0].attr_string("activation", "?"), "");
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseConvActivation, NearMissesStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 2, 4, 4});
  const ValueId w = m.random_constant("w", {2, 2, 1, 1}, 11);
  // The Add broadcasts a per-channel term: no residual of the output's shape.
  const ValueId c1 = m.node("Conv", {x, w}, "c1");
  m.output(m.node("Add", {c1, m.random_constant("per_channel", {1, 2, 1, 1}, 12)}, "y1"));
  // The conv output is itself a graph output.
  const ValueId c2 = m.node("Conv", {x, w}, "c2");
  m.output(c2);
  m.output(m.node("Relu", {c2}, "y2"));
  // The conv output has two readers.
  const ValueId c3 = m.node("Conv", {x, w}, "c3");
  m.output(m.node("Relu", {c3}, "y3"));
  m.output(m.node("Sigmoid", {c3}, "y3b"));
  // Another activation.
  m.output(m.node("Sigmoid", {m.node("Conv", {x, w}, "c4")}, "y4"));
  Graph g = m.build();
  const std::string ops = op_list(g);
  EXPECT_EQ(fuse_conv_activation(g), 0);
  EXPECT_EQ(op_list(g), ops);
}

}  // namespace
}  // namespace omni::testing
