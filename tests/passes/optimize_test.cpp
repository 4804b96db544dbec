// The pass manager on whole models built from exporter-shaped pieces.
#include "exporter_patterns.h"
#include "omni/error.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::optimize;
using graph::PassOptions;
using graph::PassResult;

PassOptions with_evaluator() {
  static const ReferenceNodeEvaluator evaluator;
  PassOptions o;
  o.evaluator = &evaluator;
  return o;
}

int rewrites_of(const std::vector<PassResult>& results, const std::string& name) {
  for (const PassResult& r : results) {
    if (r.name == name) return r.rewrites;
  }
  ADD_FAILURE() << "no pass " << name;
  return -1;
}

TEST(Optimize, RunsEveryPassInItsOrder) {
  const std::vector<std::string> names = graph::pass_names();
  ASSERT_EQ(names.size(), 12u);
  EXPECT_EQ(names.front(), "fold_constants");
  GraphMaker m;
  m.output(m.node("Relu", {m.input("x", {2})}, "y"));
  Graph g = m.graph;
  const std::vector<PassResult> results = optimize(g, with_evaluator());
  ASSERT_EQ(results.size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(results[i].name, names[i]);
    EXPECT_EQ(results[i].rewrites, 0);
  }
  PassOptions bad = with_evaluator();
  bad.disabled = {"fuse_everything"};
  EXPECT_THROW(optimize(g, bad), Error);
}

ValueId conv_bn(GraphMaker& m, ValueId x, int64_t in, int64_t out, int64_t stride, int64_t kernel, const std::string& p,
                uint32_t seed) {
  const int64_t pad = kernel / 2;
  const ValueId conv = m.node("Conv", {x, m.random_constant(p + ".weight", {out, in, kernel, kernel}, seed, -0.4f, 0.4f)},
                              p + "/Conv_output_0",
                              {{"kernel_shape", std::vector<int64_t>{kernel, kernel}},
                               {"pads", std::vector<int64_t>{pad, pad, pad, pad}},
                               {"strides", std::vector<int64_t>{stride, stride}}});
  return m.node("BatchNormalization",
                {conv, m.random_constant(p + "_bn.weight", {out}, seed + 1, 0.5f, 1.5f),
                 m.random_constant(p + "_bn.bias", {out}, seed + 2), m.random_constant(p + "_bn.running_mean", {out}, seed + 3),
                 m.random_constant(p + "_bn.running_var", {out}, seed + 4, 0.3f, 2.0f)},
                p + "/BatchNormalization_output_0", {{"epsilon", 1e-5f}, {"momentum", 0.9f}});
}

// A miniature resnet (as torchvision's resnet exports at opset 13 with BN kept, i.e. in
// training-mode-off export without do_constant_folding): stem, a downsampling basic block, head.
TEST(Optimize, ResNetStyleModel) {
  GraphMaker m;
  const ValueId x = m.input("input", {1, 3, 12, 12});
  const ValueId stem = m.node("Relu", {conv_bn(m, x, 3, 4, 2, 3, "conv1", 1)}, "/relu/Relu_output_0");
  const ValueId pool = m.node("MaxPool", {stem}, "/maxpool/MaxPool_output_0",
                              {{"kernel_shape", std::vector<int64_t>{3, 3}}, {"pads", std::vector<int64_t>{1, 1, 1, 1}},
                               {"strides", std::vector<int64_t>{2, 2}}});
  const ValueId a = m.node("Relu", {conv_bn(m, pool, 4, 8, 2, 3, "layer1.conv1", 10)}, "/layer1/relu/Relu_output_0");
  const ValueId b = conv_bn(m, a, 8, 8, 1, 3, "layer1.conv2", 20);
  const ValueId down = conv_bn(m, pool, 4, 8, 2, 1, "layer1.downsample", 30);
  const ValueId sum = m.node("Add", {b, down}, "/layer1/Add_output_0");
  const ValueId block = m.node("Relu", {sum}, "/layer1/relu_1/Relu_output_0");
  const ValueId gap = m.node("GlobalAveragePool", {block}, "/avgpool/GlobalAveragePool_output_0");
  const ValueId flat = m.node("Flatten", {gap}, "/Flatten_output_0", {{"axis", int64_t{1}}});
  m.output(m.node("Gemm", {flat, m.random_constant("fc.weight", {5, 8}, 40), m.random_constant("fc.bias", {5}, 41)}, "logits",
                  {{"transB", int64_t{1}}}));
  const Graph before = m.build();
  Graph g = before;
  const std::vector<PassResult> results = optimize(g, with_evaluator());
  EXPECT_EQ(rewrites_of(results, "fuse_conv_batch_norm"), 4);
  EXPECT_EQ(rewrites_of(results, "fuse_conv_activation"), 3);
  EXPECT_EQ(op_list(g), "FusedConv MaxPool FusedConv Conv FusedConv GlobalAveragePool Flatten Gemm");
  EXPECT_EQ(count_ops(g, "BatchNormalization"), 0);
  EXPECT_TRUE(same_results(before, g, 1e-4f, 1e-5f));
}

// One transformer encoder layer (post-norm, GELU FFN) exactly as the exporter writes its
// pieces, plus the exporter's Identity aliases of a shared bias and a Shape-computed view.
Graph exported_encoder_layer() {
  GraphMaker m;
  const AttentionDims a;  // [5, 2, 8], 2 heads
  const ValueId x = m.input("src", {5, 2, 8});
  const ValueId attn = exported_mha(m, x, x, x, a, "/self_attn", 1);
  const ValueId res1 = m.node("Add", {x, attn}, "/Add_output_0");
  const ValueId n1 = exported_layer_norm(m, res1, 8, "/norm1", 50);
  const ValueId h = exported_gelu(m, exported_linear(m, n1, 8, 16, "/linear1", 60), "/activation");
  const ValueId shared_bias = m.random_constant("linear2.bias", {8}, 70);
  const ValueId alias = m.node("Identity", {shared_bias}, "onnx::Add_99");
  const ValueId ff = m.node("Add", {alias, m.node("MatMul", {h, m.random_constant("w2", {16, 8}, 71, -0.3f, 0.3f)}, "/linear2/MatMul_output_0")},
                            "/linear2/Add_output_0");
  const ValueId n2 = exported_layer_norm(m, m.node("Add", {n1, ff}, "/Add_1_output_0"), 8, "/norm2", 80);
  // out = n2.view(n2.size(0), -1): [5, 16], the shape computed at run time in ONNX.
  const ValueId dims = m.node("Shape", {n2}, "/Shape_output_0");
  const ValueId len = m.node("Gather", {dims, m.constant_i64("/Constant_10", {}, {0})}, "/Gather_output_0", {{"axis", int64_t{0}}});
  const ValueId len1 = m.node("Unsqueeze", {len, m.dims("/Constant_11", {0})}, "/Unsqueeze_output_0");
  const ValueId shape = m.node("Concat", {len1, m.dims("/Constant_12", {-1})}, "/Concat_output_0", {{"axis", int64_t{0}}});
  m.output(m.node("Reshape", {n2, shape}, "output"));
  return m.graph;
}

TEST(Optimize, TransformerEncoderLayer) {
  Graph g = exported_encoder_layer();
  Graph before = g;  // the converter's graph cannot run as it is: fold only, as the reference
  graph::fold_constants(before, with_evaluator());
  const std::vector<PassResult> results = optimize(g, with_evaluator());
  EXPECT_EQ(count_ops(g, "Attention"), 1);
  EXPECT_EQ(count_ops(g, "LayerNormalization"), 2);
  EXPECT_EQ(count_ops(g, "Gelu"), 1);
  EXPECT_EQ(count_ops(g, "Gemm"), 6);  // q, k, v, out_proj, linear1, linear2
  for (const char* gone : {"Softmax", "Transpose", "Erf", "ReduceMean", "Shape", "Gather", "Concat", "Identity", "MatMul"}) {
    EXPECT_EQ(count_ops(g, gone), 0) << gone;
  }
  // Reshape chains collapsed: no Reshape reads another Reshape's output.
  for (const graph::Node& n : g.nodes) {
    if (n.op != "Reshape") continue;
    for (const graph::Node& p : g.nodes) EXPECT_FALSE(p.op == "Reshape" && p.outputs[0] == n.inputs[0]) << n.name;
  }
  EXPECT_EQ(rewrites_of(results, "fuse_attention"), 1);
  EXPECT_EQ(rewrites_of(results, "fuse_layer_norm"), 2);
  EXPECT_EQ(rewrites_of(results, "fuse_gelu"), 1);
  EXPECT_EQ(rewrites_of(results, "fold_constants"), 5);  // the Shape chain and the Identity of a constant
  // q, k, v projections (each Reshape/Gemm/Reshape), attention, out_proj, norm1, FFN, norm2, the view.
  EXPECT_EQ(op_list(g),
            "Reshape Gemm Reshape Reshape Gemm Reshape Reshape Gemm Reshape Attention Reshape Gemm Reshape Add "
            "LayerNormalization Reshape Gemm Reshape Gelu Reshape Gemm Reshape Add LayerNormalization Reshape");
  EXPECT_EQ(g.value(g.outputs[0]).name, "output");
  EXPECT_EQ(g.value(g.outputs[0]).shape, (Shape{5, 16}));
  EXPECT_TRUE(same_results(before, g));

  // A second run finds nothing left to do.
  for (const PassResult& r : optimize(g, with_evaluator())) EXPECT_EQ(r.rewrites, 0) << r.name;
}

TEST(Optimize, DisabledPassesDoNotRun) {
  Graph g = exported_encoder_layer();
  PassOptions o = with_evaluator();
  o.disabled = {"fuse_attention", "fuse_gelu"};
  const std::vector<PassResult> results = optimize(g, o);
  EXPECT_EQ(rewrites_of(results, "fuse_attention"), 0);
  EXPECT_EQ(count_ops(g, "Softmax"), 1);
  EXPECT_EQ(count_ops(g, "Erf"), 1);
  EXPECT_EQ(count_ops(g, "LayerNormalization"), 2);
}

// Without an evaluator the Gather/Concat of the Shape chain cannot be folded, so the Reshape
// cannot get its static shape: the converter must pass the runtime's evaluator.
TEST(Optimize, ShapeChainsNeedTheEvaluator) {
  Graph g = exported_encoder_layer();
  EXPECT_THROW(optimize(g, PassOptions{}), Error);
}

}  // namespace
}  // namespace omni::testing
