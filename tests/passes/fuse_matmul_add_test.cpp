#include "exporter_patterns.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_matmul_add;

TEST(FuseMatMulAdd, MatrixTimesConstantPlusBiasIsGemm) {
  GraphMaker m;
  const ValueId x = m.input("x", {4, 8});
  const ValueId mm = m.node("MatMul", {x, m.random_constant("w", {8, 6}, 1)}, "mm");
  m.output(m.node("Add", {m.random_constant("b", {6}, 2), mm}, "y"));  // the exporter puts the bias first
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_matmul_add(g), 1);
  ASSERT_EQ(op_list(g), "Gemm");
  EXPECT_EQ(g.nodes[0].inputs[2], g.find_value("b"));
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseMatMulAdd, MatrixPlusFullOrColumnTerm) {
  GraphMaker m;
  const ValueId x = m.input("x", {3, 4});
  const ValueId w = m.random_constant("w", {4, 5}, 3);
  m.output(m.node("Add", {m.node("MatMul", {x, w}, "mm1"), m.input("residual", {3, 5})}, "y1"));
  m.output(m.node("Add", {m.node("MatMul", {x, w}, "mm2"), m.random_constant("column", {3, 1}, 4)}, "y2"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_matmul_add(g), 2);
  EXPECT_EQ(op_list(g), "Gemm Gemm");
  EXPECT_TRUE(same_results(before, g));
}

// nn.Linear on [L, N, E]: Gemm semantics need a matrix, so the batch dims fold into the rows.
TEST(FuseMatMulAdd, Rank3ActivationBecomesReshapeGemmReshape) {
  GraphMaker m;
  m.output(exported_linear(m, m.input("x", {5, 2, 8}), 8, 6, "linear1", 5));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_matmul_add(g), 1);
  ASSERT_EQ(op_list(g), "Reshape Gemm Reshape");
  EXPECT_EQ(g.value(g.nodes[0].outputs[0]).shape, (Shape{10, 8}));
  EXPECT_EQ(g.value(g.nodes[1].outputs[0]).shape, (Shape{10, 6}));
  EXPECT_EQ(g.value(g.outputs[0]).shape, (Shape{5, 2, 6}));
  EXPECT_EQ(g.value(g.outputs[0]).name, "linear1/Add_output_0");
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseMatMulAdd, Rank3WithUnitLeadingBiasDims) {
  GraphMaker m;
  const ValueId mm = m.node("MatMul", {m.input("x", {2, 3, 4}), m.random_constant("w", {4, 5}, 6)}, "mm");
  m.output(m.node("Add", {mm, m.random_constant("b", {1, 1, 5}, 7)}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_matmul_add(g), 1);
  ASSERT_EQ(op_list(g), "Reshape Gemm Reshape");
  EXPECT_EQ(g.value(g.nodes[1].inputs[2]).shape, (Shape{5}));
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseMatMulAdd, NearMissesStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 3, 4});
  const ValueId x2 = m.input("x2", {3, 4});
  const ValueId w = m.random_constant("w", {4, 5}, 8);
  const ValueId b = m.random_constant("b", {5}, 9);
  // B is not a constant.
  m.output(m.node("Add", {m.node("MatMul", {x2, m.input("w_in", {4, 5})}, "mm1"), b}, "y1"));
  // The product is read twice.
  const ValueId mm2 = m.node("MatMul", {x2, w}, "mm2");
  m.output(m.node("Add", {mm2, b}, "y2"));
  m.output(m.node("Relu", {mm2}, "y2b"));
  // Rank 3 with a term that varies over the rows (a residual): no bias of N elements.
  m.output(m.node("Add", {m.node("MatMul", {x, w}, "mm3"), m.input("residual", {2, 3, 5})}, "y3"));
  // The Add broadcasts the product up to a larger shape.
  m.output(m.node("Add", {m.node("MatMul", {x2, w}, "mm4"), m.input("wide", {2, 3, 5})}, "y4"));
  // A batched weight.
  m.output(m.node("Add", {m.node("MatMul", {x, m.random_constant("w3", {2, 4, 5}, 10)}, "mm5"), b}, "y5"));
  Graph g = m.build();
  const std::string ops = op_list(g);
  EXPECT_EQ(fuse_matmul_add(g), 0);
  EXPECT_EQ(op_list(g), ops);
}

}  // namespace
}  // namespace omni::testing
