#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_add_relu;

TEST(FuseAddRelu, AddReluWithBroadcast) {
  GraphMaker m;
  const ValueId x = m.input("x", {3, 5});
  m.output(m.node("Relu", {m.node("Add", {m.random_constant("bias", {5}, 1), x}, "sum")}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_add_relu(g), 1);
  ASSERT_EQ(op_list(g), "AddRelu");
  EXPECT_EQ(g.nodes[0].inputs[1], g.find_value("x"));  // operand order kept
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");
  EXPECT_EQ(g.find_value("sum"), graph::kNoValue);
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseAddRelu, NearMissesStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {4});
  const ValueId y = m.input("y", {4});
  const ValueId shared = m.node("Add", {x, y}, "shared");  // read twice
  m.output(m.node("Relu", {shared}, "r1"));
  m.output(m.node("Sigmoid", {shared}, "s1"));
  const ValueId visible = m.node("Add", {x, y}, "visible");  // a graph output
  m.output(visible);
  m.output(m.node("Relu", {visible}, "r2"));
  m.output(m.node("Relu", {m.node("Sub", {x, y}, "diff")}, "r3"));  // not an Add
  Graph g = m.build();
  const std::string ops = op_list(g);
  EXPECT_EQ(fuse_add_relu(g), 0);
  EXPECT_EQ(op_list(g), ops);
}

}  // namespace
}  // namespace omni::testing
