#include "exporter_patterns.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_layer_norm;

TEST(FuseLayerNorm, ExportedOpset13Pattern) {
  GraphMaker m;
  m.output(exported_layer_norm(m, m.input("x", {2, 5, 8}), 8, "norm1", 1));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_layer_norm(g), 1);
  ASSERT_EQ(op_list(g), "LayerNormalization");
  const graph::Node& ln = g.nodes[0];
  EXPECT_EQ(ln.attr_int("axis", 0), 2);
  EXPECT_FLOAT_EQ(ln.attr_float("epsilon", 0), 1e-5f);
  ASSERT_EQ(ln.inputs.size(), 3u);
  EXPECT_EQ(ln.inputs[1], g.find_value("norm1.weight"));
  EXPECT_EQ(ln.inputs[2], g.find_value("norm1.bias"));
  EXPECT_EQ(g.value(g.outputs[0]).name, "norm1/Add_1_output_0");
  EXPECT_EQ(g.values.size(), 4u);  // x, gamma, beta, y
  EXPECT_TRUE(same_results(before, g));
}

// Written by hand (or another exporter): operands swapped, two normalized axes, no affine.
TEST(FuseLayerNorm, SwappedOperandsTwoAxesNoBeta) {
  GraphMaker m;
  const ValueId x = m.input("x", {3, 4, 6});
  const graph::Attributes axes = {{"axes", std::vector<int64_t>{1, 2}}};
  const ValueId mean = m.node("ReduceMean", {x}, "mean", axes);
  const ValueId d = m.node("Sub", {x, mean}, "d");
  const ValueId var = m.node("ReduceMean", {m.node("Pow", {d, m.constant_i64("two", {}, {2})}, "sq")}, "var",
                             {{"axes", std::vector<int64_t>{-1, -2}}});
  const ValueId s = m.node("Sqrt", {m.node("Add", {m.scalar("eps", 1e-3f), var}, "ve")}, "s");
  const ValueId n = m.node("Div", {d, s}, "n");
  m.output(m.node("Mul", {m.random_constant("gamma", {4, 6}, 2), n}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_layer_norm(g), 1);
  ASSERT_EQ(op_list(g), "LayerNormalization");
  EXPECT_EQ(g.nodes[0].attr_int("axis", 0), 1);
  EXPECT_FLOAT_EQ(g.nodes[0].attr_float("epsilon", 0), 1e-3f);
  EXPECT_EQ(g.nodes[0].inputs.size(), 2u);
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseLayerNorm, WithoutAffineGetsUnitScale) {
  GraphMaker m;
  const ValueId x = m.input("x", {4, 8});
  const graph::Attributes last = {{"axes", std::vector<int64_t>{-1}}};
  const ValueId d = m.node("Sub", {x, m.node("ReduceMean", {x}, "mean", last)}, "d");
  const ValueId var = m.node("ReduceMean", {m.node("Pow", {d, m.scalar("two", 2.0f)}, "sq")}, "var", last);
  const ValueId n = m.node("Div", {d, m.node("Sqrt", {m.node("Add", {var, m.scalar("eps", 1e-5f)}, "ve")}, "s")}, "n");
  m.output(m.node("Relu", {n}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_layer_norm(g), 1);
  ASSERT_EQ(op_list(g), "LayerNormalization Relu");
  const graph::Value& scale = g.value(g.nodes[0].inputs[1]);
  EXPECT_EQ(scale.shape, (Shape{8}));
  EXPECT_TRUE(scale.is_constant());
  EXPECT_TRUE(same_results(before, g));
}

// One LayerNorm graph with one thing changed; `change` picks which.
Graph near_miss(int change) {
  GraphMaker m;
  // [8, 8, 8]: with keepdims=0 the variance [8, 8] still broadcasts, along the wrong axes.
  const ValueId x = m.input("x", {8, 8, 8});
  const graph::Attributes last = {{"axes", std::vector<int64_t>{-1}}};
  const graph::Attributes keep0 = {{"axes", std::vector<int64_t>{-1}}, {"keepdims", int64_t{0}}};
  const graph::Attributes middle = {{"axes", std::vector<int64_t>{1}}};
  const ValueId mean = m.node("ReduceMean", {x}, "mean", change == 0 ? middle : last);
  const ValueId d = m.node("Sub", {x, mean}, "d");
  const ValueId sq = m.node("Pow", {d, m.scalar("p", change == 1 ? 3.0f : 2.0f)}, "sq");
  const ValueId var = m.node("ReduceMean", {sq}, "var", change == 2 ? keep0 : last);
  const ValueId eps = change == 3 ? m.input("eps_in", {}) : m.scalar("eps", 1e-5f);
  const ValueId ve = m.node("Add", {var, eps}, "ve");
  const ValueId s = m.node("Sqrt", {ve}, "s");
  const ValueId n = m.node("Div", {change == 4 ? m.node("Sub", {x, mean}, "d2") : d, s}, "n");
  if (change == 5) m.output(sq);  // an intermediate is a graph output
  if (change == 6) m.output(m.node("Relu", {d}, "d_reader"));  // d has a third reader
  m.output(m.node("Add", {m.node("Mul", {n, m.random_constant("g", {8}, 1)}, "gn"), m.random_constant("b", {8}, 2)}, "y"));
  return m.build();
}

TEST(FuseLayerNorm, NearMissesStay) {
  for (int change = 0; change < 7; ++change) {
    Graph g = near_miss(change);
    const std::string ops = op_list(g);
    EXPECT_EQ(fuse_layer_norm(g), 0) << "change " << change;
    EXPECT_EQ(op_list(g), ops) << "change " << change;
  }
}

}  // namespace
}  // namespace omni::testing
