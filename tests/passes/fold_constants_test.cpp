#include "omni/error.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fold_constants;
using graph::PassOptions;

PassOptions with_evaluator() {
  static const ReferenceNodeEvaluator evaluator;
  PassOptions o;
  o.evaluator = &evaluator;
  return o;
}

std::vector<int64_t> constant_ints(const Graph& g, const std::string& name) {
  const graph::Value& v = g.value(g.find_value(name));
  EXPECT_TRUE(v.is_constant()) << name;
  if (!v.is_constant()) return {};
  const auto* p = v.constant->as<int64_t>();
  return std::vector<int64_t>(p, p + graph::numel(v.shape));
}

TEST(FoldConstants, ShapeOfStaticValueNeedsNoEvaluator) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3, 4});
  m.output(m.node("Shape", {x}, "dims"));
  m.output(m.node("Shape", {x}, "middle", {{"start", int64_t{1}}, {"end", int64_t{-1}}}));
  Graph g = m.graph;
  EXPECT_EQ(fold_constants(g), 2);
  EXPECT_TRUE(g.nodes.empty());
  EXPECT_EQ(constant_ints(g, "dims"), (std::vector<int64_t>{2, 3, 4}));
  EXPECT_EQ(constant_ints(g, "middle"), (std::vector<int64_t>{3}));
  EXPECT_EQ(g.value(g.outputs[0]).name, "dims");
  EXPECT_TRUE(same_results(m.build(), g));
}

TEST(FoldConstants, WithoutEvaluatorOnlyShapeFolds) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3});
  const ValueId dims = m.node("Shape", {x}, "dims");
  m.output(m.node("Gather", {dims, m.constant_i64("zero", {}, {0})}, "first"));
  Graph g = m.graph;
  EXPECT_EQ(fold_constants(g), 1);
  EXPECT_EQ(op_list(g), "Gather");
  EXPECT_EQ(fold_constants(g, with_evaluator()), 1);
  EXPECT_TRUE(g.nodes.empty());
  EXPECT_EQ(constant_ints(g, "first"), (std::vector<int64_t>{2}));
}

// x.view(x.size(0), -1) as PyTorch exports it: the Reshape's shape is computed from Shape, so
// the unfolded graph cannot even be shape-inferred with static shapes; folding infers as it goes.
TEST(FoldConstants, ViewChainCollapsesIntoConstantReshape) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3, 4});
  const ValueId relu = m.node("Relu", {x}, "relu");
  const ValueId dims = m.node("Shape", {relu}, "/Shape_output_0");
  const ValueId n = m.node("Gather", {dims, m.constant_i64("/Constant_output_0", {}, {0})}, "/Gather_output_0",
                           {{"axis", int64_t{0}}});
  const ValueId n1 = m.node("Unsqueeze", {n, m.dims("/Constant_1", {0})}, "/Unsqueeze_output_0");
  const ValueId shape = m.node("Concat", {n1, m.dims("/Constant_2", {-1})}, "/Concat_output_0", {{"axis", int64_t{0}}});
  m.output(m.node("Reshape", {relu, shape}, "y"));
  EXPECT_THROW(graph::infer_shapes(m.graph), Error);

  Graph g = m.graph;
  EXPECT_EQ(fold_constants(g, with_evaluator()), 4);
  EXPECT_EQ(op_list(g), "Relu Reshape");
  EXPECT_EQ(g.value(g.find_value("y")).shape, (Shape{2, 12}));
  EXPECT_EQ(constant_ints(g, "/Concat_output_0"), (std::vector<int64_t>{2, -1}));
  EXPECT_EQ(g.values.size(), 4u);  // x, relu, the shape constant, y: the chain's constants are gone

  GraphMaker reference;
  const ValueId rx = reference.node("Relu", {reference.input("x", {2, 3, 4})}, "relu");
  reference.output(reference.node("Reshape", {rx, reference.dims("s", {2, 12})}, "y"));
  EXPECT_TRUE(same_results(reference.build(), g));
}

// nn.MultiheadAttention's packed in-projection split (batch_first or masked exports): the
// Slice bounds are computed from Shape(...)[-1] with Add/Div/Mul on int64 tensors.
TEST(FoldConstants, PackedProjectionSliceBoundsFold) {
  GraphMaker m;
  const ValueId x = m.input("x", {5, 2, 8});
  const ValueId packed = m.node("MatMul", {x, m.random_constant("w", {8, 24}, 1)}, "/MatMul_output_0");
  const ValueId shape = m.node("Shape", {packed}, "/Shape_output_0");
  const ValueId last = m.dims("/Constant_output_0", {-1});
  const ValueId e = m.node("Gather", {shape, last}, "/Gather_output_0", {{"axis", int64_t{0}}});
  const ValueId e2 = m.node("Add", {e, m.dims("/Constant_2", {2})}, "/Add_1_output_0");
  const ValueId third = m.node("Div", {e2, m.dims("/Constant_3", {3})}, "/Div_output_0");
  const ValueId end_q = m.node("Mul", {third, m.dims("/Constant_4", {1})}, "/Mul_output_0");
  m.output(m.node("Slice", {packed, m.dims("/Constant_1", {0}), end_q, last}, "q"));
  const ValueId end_k = m.node("Mul", {third, m.dims("/Constant_5", {2})}, "/Mul_1_output_0");
  m.output(m.node("Slice", {packed, end_q, end_k, last}, "k"));

  Graph g = m.graph;
  EXPECT_EQ(fold_constants(g, with_evaluator()), 6);
  EXPECT_EQ(op_list(g), "MatMul Slice Slice");
  EXPECT_EQ(constant_ints(g, "/Mul_output_0"), (std::vector<int64_t>{8}));
  EXPECT_EQ(constant_ints(g, "/Mul_1_output_0"), (std::vector<int64_t>{16}));

  GraphMaker reference;
  const ValueId rp = reference.node("MatMul", {reference.input("x", {5, 2, 8}), reference.random_constant("w", {8, 24}, 1)}, "p");
  const ValueId axes = reference.dims("axes", {-1});
  reference.output(reference.node("Slice", {rp, reference.dims("s0", {0}), reference.dims("s8", {8}), axes}, "q"));
  reference.output(reference.node("Slice", {rp, reference.dims("t8", {8}), reference.dims("t16", {16}), axes}, "k"));
  EXPECT_TRUE(same_results(reference.build(), g));
}

TEST(FoldConstants, ConstantWeightTransposeFolds) {
  GraphMaker m;
  const ValueId x = m.input("x", {3, 4});
  const ValueId wt = m.node("Transpose", {m.random_constant("w", {5, 4}, 2)}, "w_t");
  m.output(m.node("MatMul", {x, wt}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fold_constants(g, with_evaluator()), 1);
  EXPECT_EQ(op_list(g), "MatMul");
  EXPECT_TRUE(g.value(g.find_value("w_t")).is_constant());
  EXPECT_EQ(g.find_value("w"), graph::kNoValue);  // the unused original is dropped
  EXPECT_TRUE(same_results(before, g));
}

TEST(FoldConstants, FoldedGraphOutputKeepsItsName) {
  GraphMaker m;
  m.input("x", {2});
  m.output(m.node("Mul", {m.constant("a", {2}, {1.5f, 2.0f}), m.constant("b", {2}, {2.0f, -3.0f})}, "out"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fold_constants(g, with_evaluator()), 1);
  EXPECT_TRUE(g.nodes.empty());
  ASSERT_EQ(g.outputs.size(), 1u);
  EXPECT_EQ(g.value(g.outputs[0]).name, "out");
  EXPECT_EQ(run_graph(g, 1).floats(0), (std::vector<float>{3.0f, -6.0f}));
  EXPECT_TRUE(same_results(before, g));
}

TEST(FoldConstants, LargeOutputsStayUnlessAllowed) {
  GraphMaker m;
  m.input("x", {1});
  m.output(m.node("ConstantOfShape", {m.dims("shape", {1024, 1024})}, "zeros"));
  Graph g = m.build();
  EXPECT_EQ(fold_constants(g, with_evaluator()), 0);  // 4 MiB from 16 bytes
  PassOptions generous = with_evaluator();
  generous.max_folded_bytes = size_t{8} << 20;
  EXPECT_EQ(fold_constants(g, generous), 1);
}

TEST(FoldConstants, NodesReadingGraphInputsStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {2});
  m.output(m.node("Add", {x, m.constant("one", {2}, {1.0f, 1.0f})}, "y"));
  Graph g = m.graph;
  EXPECT_EQ(fold_constants(g, with_evaluator()), 0);
  EXPECT_EQ(op_list(g), "Add");
  EXPECT_EQ(g.value(g.find_value("y")).shape, (Shape{2}));  // but it is inferred
}

struct FailingEvaluator : graph::NodeEvaluator {
  std::vector<graph::TensorData> evaluate(const Graph&, const graph::Node& node) const override {
    throw Error(node.label() + ": no kernel");
  }
};

TEST(FoldConstants, NodeTheEvaluatorCannotRunStays) {
  GraphMaker m;
  m.input("x", {1});
  m.output(m.node("Neg", {m.constant("c", {1}, {2.0f})}, "y"));
  Graph g = m.build();
  const FailingEvaluator failing;
  PassOptions o;
  o.evaluator = &failing;
  EXPECT_EQ(fold_constants(g, o), 0);
  EXPECT_EQ(op_list(g), "Neg");
}

TEST(ReferenceNodeEvaluator, RunsOneNodeOnConstants) {
  GraphMaker m;
  const ValueId a = m.constant("a", {2, 2}, {1, 2, 3, 4});
  m.node("Mul", {a, a}, "squared");  // one value read twice
  const Graph g = m.build();
  const ReferenceNodeEvaluator evaluator;
  const std::vector<graph::TensorData> out = evaluator.evaluate(g, g.nodes[0]);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].size(), 16u);
  EXPECT_EQ(std::vector<float>(out[0].as<float>(), out[0].as<float>() + 4), (std::vector<float>{1, 4, 9, 16}));
}

TEST(ReferenceNodeEvaluator, RejectsNonConstantInputs) {
  GraphMaker m;
  m.node("Relu", {m.input("x", {2})}, "y");
  const Graph g = m.build();
  EXPECT_THROW(ReferenceNodeEvaluator().evaluate(g, g.nodes[0]), Error);
}

}  // namespace
}  // namespace omni::testing
