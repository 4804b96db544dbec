#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_reshape_chain;

TEST(FuseReshapeChain, ReshapeOfReshapeIsOneReshape) {
  GraphMaker m;
  const ValueId r = m.node("Relu", {m.input("x", {2, 3, 4})}, "r");
  const ValueId a = m.node("Reshape", {r, m.dims("s1", {6, 4})}, "a");
  const ValueId b = m.node("Reshape", {a, m.dims("s2", {3, 0, -1})}, "b");
  m.output(m.node("Sigmoid", {b}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_reshape_chain(g), 1);
  EXPECT_EQ(op_list(g), "Relu Reshape Sigmoid");
  EXPECT_EQ(g.nodes[1].inputs[0], g.find_value("r"));
  EXPECT_EQ(g.value(g.nodes[1].outputs[0]).shape, (Shape{3, 4, 2}));
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseReshapeChain, UnsqueezeSqueezeFlattenChainsAndNoOpReshapes) {
  GraphMaker m;
  const ValueId r = m.node("Relu", {m.input("x", {2, 3})}, "r");
  const ValueId u = m.node("Unsqueeze", {r, m.dims("axes", {0})}, "u");
  const ValueId s = m.node("Squeeze", {u, m.dims("axes0", {0})}, "s");  // back to [2, 3]
  const ValueId f = m.node("Flatten", {s}, "f", {{"axis", int64_t{1}}});   // [2, 3] again
  m.output(m.node("Reshape", {f, m.dims("same", {2, 3})}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_GE(fuse_reshape_chain(g), 1);
  EXPECT_EQ(op_list(g), "Relu");
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");  // Relu writes the output now
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseReshapeChain, SharedInnerReshapeStays) {
  GraphMaker m;
  const ValueId r = m.node("Relu", {m.input("x", {4, 6})}, "r");
  const ValueId a = m.node("Reshape", {r, m.dims("s1", {24})}, "a");
  m.output(a);
  m.output(m.node("Reshape", {a, m.dims("s2", {2, 12})}, "b"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_reshape_chain(g), 1);
  EXPECT_EQ(op_list(g), "Relu Reshape Reshape");
  EXPECT_EQ(g.nodes[2].inputs[0], g.find_value("r"));
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseReshapeChain, LoneReshapesStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {4, 6});
  m.output(m.node("Reshape", {x, m.dims("s", {24})}, "a"));
  m.output(m.node("Reshape", {x, m.dims("t", {4, 6})}, "same_as_input"));  // a graph input cannot be renamed
  Graph g = m.build();
  EXPECT_EQ(fuse_reshape_chain(g), 0);
  EXPECT_EQ(op_list(g), "Reshape Reshape");
}

}  // namespace
}  // namespace omni::testing
