#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::deduplicate_constants;

size_t constant_count(const Graph& g) {
  size_t n = 0;
  for (const graph::Value& v : g.values) n += v.is_constant();
  return n;
}

// Two layers whose weights are equal copies (a tied weight the exporter or a pass copied).
TEST(DeduplicateConstants, EqualCopiesBecomeOneValue) {
  GraphMaker m;
  const std::vector<float> w = random_floats(12, 3);
  const ValueId first = m.node("MatMul", {m.input("x", {2, 4}), m.constant("w0", {4, 3}, w)}, "h");
  const ValueId second = m.node("MatMul", {m.node("Relu", {first}, "r"), m.constant("w1", {3, 4}, random_floats(12, 4))}, "h2");
  m.output(m.node("MatMul", {second, m.constant("w2", {4, 3}, w)}, "y"));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(deduplicate_constants(g), 1);
  EXPECT_EQ(constant_count(g), 2u);
  EXPECT_EQ(g.nodes[0].inputs[1], g.nodes[3].inputs[1]);
  EXPECT_EQ(g.value(g.nodes[0].inputs[1]).name, "w0");  // the first copy stays
  EXPECT_TRUE(same_results(before, g));
  EXPECT_EQ(deduplicate_constants(g), 0);
}

TEST(DeduplicateConstants, DifferentShapeOrBytesStayApart) {
  GraphMaker m;
  const ValueId x = m.input("x", {2, 2});
  const ValueId a = m.node("Add", {x, m.constant("a", {2, 2}, {1, 2, 3, 4})}, "a_out");
  const ValueId b = m.node("Add", {a, m.constant("b", {1, 2, 2}, {1, 2, 3, 4})}, "b_out");  // other shape
  const ValueId c = m.node("Add", {b, m.constant("c", {2, 2}, {1, 2, 3, 5})}, "c_out");  // other bytes
  m.output(c);
  Graph g = m.build();
  EXPECT_EQ(deduplicate_constants(g), 0);
  EXPECT_EQ(constant_count(g), 3u);
}

TEST(DeduplicateConstants, AConstantGraphOutputKeepsItsValue) {
  GraphMaker m;
  const ValueId kept = m.constant("table", {3}, {1, 2, 3});
  m.output(m.node("Add", {m.input("x", {3}), m.constant("copy", {3}, {1, 2, 3})}, "y"));
  m.output(kept);
  Graph g = m.build();
  EXPECT_EQ(deduplicate_constants(g), 0);  // the copy is the only candidate; "table" is an output
  EXPECT_NE(g.find_value("table"), graph::kNoValue);
}

}  // namespace
}  // namespace omni::testing
