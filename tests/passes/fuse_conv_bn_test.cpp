#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_conv_batch_norm;

// BatchNormalization's four parameters, var positive.
std::vector<ValueId> bn_params(GraphMaker& m, const std::string& p, int64_t c, uint32_t seed) {
  return {m.random_constant(p + ".weight", {c}, seed, 0.5f, 1.5f), m.random_constant(p + ".bias", {c}, seed + 1),
          m.random_constant(p + ".running_mean", {c}, seed + 2), m.random_constant(p + ".running_var", {c}, seed + 3, 0.2f, 2.0f)};
}

ValueId batch_norm(GraphMaker& m, ValueId x, const std::vector<ValueId>& params, const std::string& out) {
  return m.node("BatchNormalization", {x, params[0], params[1], params[2], params[3]}, out, {{"epsilon", 1e-5f}});
}

TEST(FuseConvBatchNorm, ConvWithBiasFolds) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3, 7, 7});
  const ValueId conv = m.node("Conv", {x, m.random_constant("w", {4, 3, 3, 3}, 1), m.random_constant("b", {4}, 2)}, "conv",
                              {{"pads", std::vector<int64_t>{1, 1, 1, 1}}, {"strides", std::vector<int64_t>{2, 2}}});
  m.output(batch_norm(m, conv, bn_params(m, "bn", 4, 3), "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_batch_norm(g), 1);
  EXPECT_EQ(op_list(g), "Conv");
  EXPECT_EQ(g.value(g.nodes[0].outputs[0]).name, "y");
  EXPECT_EQ(g.nodes[0].attr_ints("strides"), (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(g.find_value("bn.running_mean"), graph::kNoValue);  // the BN parameters are gone
  EXPECT_TRUE(same_results(before, g, 1e-4f, 1e-5f));
}

// ResNet's convs have no bias; a grouped (depthwise-like) conv folds per output channel too.
TEST(FuseConvBatchNorm, BiasFreeGroupedConvFolds) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 4, 5, 5});
  const ValueId conv = m.node("Conv", {x, m.random_constant("w", {6, 2, 3, 3}, 4)}, "conv", {{"group", int64_t{2}}});
  m.output(m.node("Relu", {batch_norm(m, conv, bn_params(m, "bn", 6, 5), "bn_out")}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_conv_batch_norm(g), 1);
  EXPECT_EQ(op_list(g), "Conv Relu");
  EXPECT_EQ(g.nodes[0].inputs.size(), 3u);  // gained a bias
  EXPECT_TRUE(same_results(before, g, 1e-4f, 1e-5f));
}

TEST(FuseConvBatchNorm, NearMissesStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {1, 2, 4, 4});
  const ValueId w = m.random_constant("w", {2, 2, 1, 1}, 6);
  // The conv output is read by someone else too.
  const ValueId shared = m.node("Conv", {x, w}, "shared");
  m.output(batch_norm(m, shared, bn_params(m, "bn1", 2, 7), "y1"));
  m.output(m.node("Relu", {shared}, "side"));
  // The BN statistics are not constants.
  const ValueId c2 = m.node("Conv", {x, w}, "c2");
  std::vector<ValueId> live = bn_params(m, "bn2", 2, 8);
  live[2] = m.input("mean_from_outside", {2});
  m.output(batch_norm(m, c2, live, "y2"));
  // The weights are not constants.
  const ValueId c3 = m.node("Conv", {x, m.input("w_in", {2, 2, 1, 1})}, "c3");
  m.output(batch_norm(m, c3, bn_params(m, "bn3", 2, 9), "y3"));
  // BN after something that is no Conv.
  m.output(batch_norm(m, m.node("Relu", {x}, "r"), bn_params(m, "bn4", 2, 10), "y4"));
  Graph g = m.build();
  const std::string ops = op_list(g);
  EXPECT_EQ(fuse_conv_batch_norm(g), 0);
  EXPECT_EQ(op_list(g), ops);
}

}  // namespace
}  // namespace omni::testing
