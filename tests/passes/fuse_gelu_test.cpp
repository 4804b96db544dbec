#include <cmath>

#include "exporter_patterns.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_gelu;

TEST(FuseGelu, TorchGeluExport) {
  GraphMaker m;
  const ValueId x = m.node("Relu", {m.input("x", {2, 5, 8})}, "pre");  // a node output, as in a model
  m.output(exported_gelu(m, m.node("Sub", {x, m.scalar("shift", 1.0f)}, "h"), "act"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_gelu(g), 1);
  ASSERT_EQ(op_list(g), "Relu Sub Gelu");
  EXPECT_EQ(g.nodes[2].inputs[0], g.find_value("h"));
  EXPECT_EQ(g.value(g.outputs[0]).name, "act/Mul_1_output_0");
  EXPECT_EQ(g.values.size(), 5u);  // x, pre, shift, h, y: nothing of the pattern is left
  EXPECT_TRUE(same_results(before, g));
}

// The other orders: x * (1/sqrt2), 1 + erf, (x * 0.5) * a, (a * 0.5) * x, Mul(a, x).
TEST(FuseGelu, OtherExporterForms) {
  GraphMaker m;
  const ValueId x = m.input("x", {3, 7});
  const float inv_sqrt2 = 0.70710677f;
  {  // Keras/TF: 0.5 * x * (1 + erf(x * 0.7071))
    const ValueId e = m.node("Erf", {m.node("Mul", {x, m.scalar("c1", inv_sqrt2)}, "a1")}, "e1");
    const ValueId a = m.node("Add", {m.scalar("one1", 1.0f), e}, "p1");
    m.output(m.node("Mul", {m.node("Mul", {m.scalar("half1", 0.5f), x}, "hx1"), a}, "y1"));
  }
  {  // (a * 0.5) * x
    const ValueId e = m.node("Erf", {m.node("Div", {x, m.scalar("c2", std::sqrt(2.0f))}, "a2")}, "e2");
    const ValueId a = m.node("Add", {e, m.scalar("one2", 1.0f)}, "p2");
    m.output(m.node("Mul", {x, m.node("Mul", {a, m.scalar("half2", 0.5f)}, "ha2")}, "y2"));
  }
  {  // Mul(a, x) then Mul(0.5, .)
    const ValueId e = m.node("Erf", {m.node("Mul", {m.scalar("c3", inv_sqrt2), x}, "a3")}, "e3");
    const ValueId a = m.node("Add", {e, m.scalar("one3", 1.0f)}, "p3");
    m.output(m.node("Mul", {m.scalar("half3", 0.5f), m.node("Mul", {a, x}, "xa3")}, "y3"));
  }
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_gelu(g), 3);
  EXPECT_EQ(op_list(g), "Gelu Gelu Gelu");
  EXPECT_TRUE(same_results(before, g));
}

// The torch form with one constant or wire changed; `change` picks which.
Graph near_miss(int change) {
  GraphMaker m;
  const ValueId x = m.input("x", {4, 4});
  const ValueId other = m.input("other", {4, 4});
  const ValueId div = m.node("Div", {x, m.scalar("c", change == 0 ? 2.0f : 1.4142135f)}, "div");
  const ValueId erf = m.node("Erf", {div}, "erf");
  const ValueId add = m.node("Add", {erf, m.scalar("one", change == 1 ? 2.0f : 1.0f)}, "add");
  const ValueId mul = m.node("Mul", {change == 2 ? other : x, add}, "mul");
  m.output(m.node("Mul", {mul, m.scalar("half", change == 3 ? 0.6f : 0.5f)}, "y"));
  if (change == 4) m.output(erf);                                   // an intermediate is read outside
  if (change == 5) m.output(m.node("Relu", {add}, "add_reader"));    // a second reader
  if (change == 6) m.node("Tanh", {div}, "div_reader");              // a dead but present reader
  return m.build();
}

TEST(FuseGelu, NearMissesStay) {
  for (int change = 0; change < 7; ++change) {
    Graph g = near_miss(change);
    const std::string ops = op_list(g);
    EXPECT_EQ(fuse_gelu(g), 0) << "change " << change;
    EXPECT_EQ(op_list(g), ops) << "change " << change;
  }
}

// 0.5 as a [1] constant on a rank-0 x would make the output [1]: not the same op.
TEST(FuseGelu, ShapeChangingConstantsStay) {
  GraphMaker m;
  const ValueId x = m.input("x", {});
  const ValueId e = m.node("Erf", {m.node("Div", {x, m.scalar("c", 1.4142135f)}, "d")}, "e");
  const ValueId a = m.node("Add", {e, m.scalar("one", 1.0f)}, "a");
  m.output(m.node("Mul", {m.node("Mul", {x, a}, "xa"), m.constant("half", {1}, {0.5f})}, "y"));
  Graph g = m.build();
  EXPECT_EQ(fuse_gelu(g), 0);
}

}  // namespace
}  // namespace omni::testing
