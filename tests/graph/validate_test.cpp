#include <gtest/gtest.h>

#include "omni/error.h"
#include "omni/graph/graph.h"

namespace omni::graph {
namespace {

// x -> Relu -> a -> Relu -> b
Graph chain() {
  Graph g;
  const ValueId x = g.add_input("x", DType::kFloat32, {2, 3});
  const ValueId a = g.add_value("a", DType::kFloat32, {});
  const ValueId b = g.add_value("b", DType::kFloat32, {});
  g.add_node("Relu", {x}, {a}, {}, "r1");
  g.add_node("Relu", {a}, {b}, {}, "r2");
  g.outputs = {b};
  return g;
}

void expect_error(const Graph& g, const std::string& fragment) {
  try {
    validate(g);
    FAIL() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Validate, AcceptsAWellFormedGraph) {
  Graph g = chain();
  EXPECT_NO_THROW(validate(g));
  infer_shapes(g);
  EXPECT_EQ(g.value(g.outputs[0]).shape, (Shape{2, 3}));
}

TEST(Validate, RejectsAnUnknownOp) {
  Graph g = chain();
  g.nodes[0].op = "FancyOp";
  expect_error(g, "unsupported op type 'FancyOp'");
}

TEST(Validate, RejectsAValueDefinedTwice) {
  Graph g = chain();
  g.nodes[1].outputs = {1};  // r2 also writes 'a'
  expect_error(g, "defined more than once");
}

TEST(Validate, RejectsAnUndefinedInput) {
  Graph g = chain();
  const ValueId ghost = g.add_value("ghost", DType::kFloat32, {2, 3});
  g.nodes[0].inputs = {ghost};
  expect_error(g, "input 'ghost' is never defined");
}

TEST(Validate, RejectsAnOutOfRangeValueIndex) {
  Graph g = chain();
  g.nodes[0].inputs = {99};
  expect_error(g, "out of range");
  g = chain();
  g.outputs = {-3};
  expect_error(g, "out of range");
}

TEST(Validate, RejectsACycle) {
  Graph g = chain();
  g.inputs.clear();
  g.nodes[0].inputs = {2};  // r1 reads r2's output
  expect_error(g, "cycle");
}

TEST(Validate, RejectsWrongArity) {
  Graph g = chain();
  g.nodes[0].inputs = {0, 0};
  expect_error(g, "takes 1..1 inputs, got 2");
}

TEST(Validate, RejectsUnknownAttributes) {
  Graph g = chain();
  g.nodes[0].attrs["alpha"] = 1.0f;
  expect_error(g, "unknown attribute 'alpha'");
}

TEST(Validate, RejectsAConstantGraphInput) {
  Graph g = chain();
  const std::vector<float> w(6, 1.0f);
  g.values[0].constant = TensorData::copy_of<float>(w);
  expect_error(g, "must not be a constant");
}

TEST(Validate, RejectsAConstantOfTheWrongSize) {
  Graph g;
  const std::vector<float> w(5, 1.0f);
  g.values.push_back(Value{"w", DType::kFloat32, {2, 3}, TensorData::copy_of<float>(w)});
  expect_error(g, "holds 20 bytes");
}

TEST(TopologicalOrder, SortsProducersFirstAndKeepsOrderedGraphs) {
  Graph g = chain();
  EXPECT_EQ(topological_order(g), (std::vector<size_t>{0, 1}));
  std::swap(g.nodes[0], g.nodes[1]);
  EXPECT_EQ(topological_order(g), (std::vector<size_t>{1, 0}));
  EXPECT_NO_THROW(infer_shapes(g));
}

TEST(InferShapes, MustMatchRejectsAWrongStoredShape) {
  Graph g = chain();
  infer_shapes(g);
  g.value(2).shape = {3, 2};
  EXPECT_THROW(infer_shapes(g, ExistingShapes::kMustMatch), Error);
}

}  // namespace
}  // namespace omni::graph
