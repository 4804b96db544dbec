// Older op versions are rewritten into the opset-17 form of our IR: attributes that later
// opsets take as inputs become constant inputs, and the 2-D Softmax of opsets < 13 becomes
// Flatten + Softmax + Reshape. Each test checks the graph form and the numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <span>

#include "omni/onnx_import/convert.h"
#include "onnx_builder.h"
#include "op_test.h"

namespace omni::testing {
namespace {

using onnx::TensorProto;
using onnx_import::convert_model;

std::vector<std::vector<float>> run(graph::Graph g, const std::vector<float>& x) {
  Session s = Session::from_graph(std::move(g), OpTest::reference_options());
  auto in = s.input(0).values<float>();
  EXPECT_EQ(in.size(), x.size());
  std::copy(x.begin(), x.end(), in.begin());
  s.run();
  std::vector<std::vector<float>> outs;
  for (size_t k = 0; k < s.num_outputs(); ++k) {
    const auto v = s.output(k).values<float>();
    outs.emplace_back(v.begin(), v.end());
  }
  return outs;
}

std::vector<int64_t> constant_ints(const graph::Graph& g, graph::ValueId id) {
  const graph::Value& v = g.value(id);
  EXPECT_TRUE(v.is_constant()) << v.name;
  EXPECT_EQ(v.dtype, DType::kInt64) << v.name;
  if (!v.is_constant()) return {};
  return std::vector<int64_t>(v.constant->as<int64_t>(), v.constant->as<int64_t>() + v.constant->size() / 8);
}

std::vector<float> iota_floats(size_t n, float start = 0.0f, float step = 1.0f) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = start + step * static_cast<float>(i);
  return v;
}

// One node `op` over input x (float, `dims`) with `axes` as attribute (opset < 13) or as an
// initializer input (opset >= 13).
OnnxModel axes_model(int64_t opset, const std::string& op, const std::vector<int64_t>& dims,
                     const std::vector<int64_t>& axes, const std::string& axes_name = "axes") {
  OnnxModel m(opset);
  m.input("x", TensorProto::FLOAT, dims);
  if (opset < 13) {
    attr_ints(m.node(op, {"x"}, {"y"}, "n"), axes_name, axes);
  } else {
    set_int64s(m.initializer("axes_in"), {static_cast<int64_t>(axes.size())}, axes);
    m.node(op, {"x", "axes_in"}, {"y"}, "n");
  }
  m.output("y");
  return m;
}

TEST(OnnxOpset, SqueezeAxesAttributeBecomesAConstantInput) {
  for (int64_t opset : {11, 13}) {
    const graph::Graph g = convert_model(axes_model(opset, "Squeeze", {1, 3, 1, 2}, {0, -2}).proto);
    ASSERT_EQ(g.nodes.size(), 1u) << opset;
    const graph::Node& n = g.nodes[0];
    EXPECT_TRUE(n.attrs.empty()) << opset;
    ASSERT_EQ(n.inputs.size(), 2u) << opset;
    EXPECT_EQ(constant_ints(g, n.inputs[1]), (std::vector<int64_t>{0, -2})) << opset;
    EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{3, 2})) << opset;
    const std::vector<float> x = iota_floats(6);
    EXPECT_EQ(run(g, x)[0], x) << opset;
  }
}

TEST(OnnxOpset, SqueezeWithoutAxesRemovesEveryOne) {
  OnnxModel m(11);
  m.input("x", TensorProto::FLOAT, {1, 3, 1});
  m.node("Squeeze", {"x"}, {"y"});
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  EXPECT_EQ(g.nodes[0].inputs.size(), 1u);
  EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{3}));
}

TEST(OnnxOpset, UnsqueezeAxesAttributeBecomesAConstantInput) {
  for (int64_t opset : {11, 13}) {
    const graph::Graph g = convert_model(axes_model(opset, "Unsqueeze", {2, 3}, {0, 3}).proto);
    ASSERT_EQ(g.nodes[0].inputs.size(), 2u) << opset;
    EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[1]), (std::vector<int64_t>{0, 3})) << opset;
    EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{1, 2, 3, 1})) << opset;
  }
}

TEST(OnnxOpset, ReduceSumAxesAttributeBecomesAConstantInput) {
  const std::vector<float> x = {1, 2, 3, 10, 20, 30};  // [2, 3]
  for (int64_t opset : {11, 13}) {
    OnnxModel m = axes_model(opset, "ReduceSum", {2, 3}, {-1});
    attr_int(*m.graph().mutable_node(0), "keepdims", 0);
    const graph::Graph g = convert_model(m.proto);
    ASSERT_EQ(g.nodes.size(), 1u);
    const graph::Node& n = g.nodes[0];
    EXPECT_EQ(n.attrs.count("axes"), 0u) << opset;
    EXPECT_EQ(n.attr_int("keepdims", 1), 0) << opset;
    ASSERT_EQ(n.inputs.size(), 2u) << opset;
    EXPECT_EQ(constant_ints(g, n.inputs[1]), (std::vector<int64_t>{-1})) << opset;
    EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{2})) << opset;
    EXPECT_EQ(run(g, x)[0], (std::vector<float>{6, 60})) << opset;
  }
}

TEST(OnnxOpset, ReduceSumWithoutAxesReducesEverything) {
  for (int64_t opset : {11, 13}) {
    OnnxModel m(opset);
    m.input("x", TensorProto::FLOAT, {2, 3});
    m.node("ReduceSum", {"x"}, {"y"});
    m.output("y");
    const graph::Graph g = convert_model(m.proto);
    EXPECT_EQ(g.nodes[0].inputs.size(), 1u) << opset;
    EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{1, 1})) << opset;
    EXPECT_EQ(run(g, {1, 2, 3, 10, 20, 30})[0], (std::vector<float>{66})) << opset;
  }
}

TEST(OnnxOpset, SplitAttributeBecomesAConstantInput) {
  for (int64_t opset : {11, 13}) {
    OnnxModel m(opset);
    m.input("x", TensorProto::FLOAT, {5});
    if (opset < 13) {
      attr_ints(m.node("Split", {"x"}, {"a", "b"}), "split", {2, 3});
    } else {
      set_int64s(m.initializer("sizes"), {2}, {2, 3});
      m.node("Split", {"x", "sizes"}, {"a", "b"});
    }
    m.output("a").output("b");
    const graph::Graph g = convert_model(m.proto);
    ASSERT_EQ(g.nodes[0].inputs.size(), 2u) << opset;
    EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[1]), (std::vector<int64_t>{2, 3})) << opset;
    const auto outs = run(g, {1, 2, 3, 4, 5});
    EXPECT_EQ(outs[0], (std::vector<float>{1, 2})) << opset;
    EXPECT_EQ(outs[1], (std::vector<float>{3, 4, 5})) << opset;
  }
}

TEST(OnnxOpset, ClipBoundAttributesBecomeConstantInputs) {
  OnnxModel both(6);
  both.input("x", TensorProto::FLOAT, {4});
  auto& n = both.node("Clip", {"x"}, {"y"});
  attr_float(n, "min", -0.5f);
  attr_float(n, "max", 0.5f);
  both.output("y");
  const graph::Graph g = convert_model(both.proto);
  ASSERT_EQ(g.nodes[0].inputs.size(), 3u);
  EXPECT_TRUE(g.nodes[0].attrs.empty());
  EXPECT_EQ(run(g, {-2, -0.25f, 0.25f, 2})[0], (std::vector<float>{-0.5f, -0.25f, 0.25f, 0.5f}));

  OnnxModel only_max(6);
  only_max.input("x", TensorProto::FLOAT, {3});
  attr_float(only_max.node("Clip", {"x"}, {"y"}), "max", 1.0f);
  only_max.output("y");
  const graph::Graph h = convert_model(only_max.proto);
  ASSERT_EQ(h.nodes[0].inputs.size(), 3u);
  EXPECT_EQ(h.nodes[0].inputs[1], graph::kNoValue);
  EXPECT_EQ(run(h, {-5, 0.5f, 5})[0], (std::vector<float>{-5, 0.5f, 1}));
}

TEST(OnnxOpset, DropoutRatioAttributeBecomesAConstantInput) {
  OnnxModel m(10);
  m.input("x", TensorProto::FLOAT, {3});
  attr_float(m.node("Dropout", {"x"}, {"y"}), "ratio", 0.3f);
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.nodes[0].inputs.size(), 2u);
  const graph::Value& ratio = g.value(g.nodes[0].inputs[1]);
  ASSERT_TRUE(ratio.is_constant());
  EXPECT_EQ(ratio.constant->as<float>()[0], 0.3f);
  EXPECT_EQ(run(g, {1, 2, 3})[0], (std::vector<float>{1, 2, 3}));  // inference: identity
}

TEST(OnnxOpset, PadAttributesBecomeConstantInputs) {
  OnnxModel m(10);
  m.input("x", TensorProto::FLOAT, {2, 2});
  auto& n = m.node("Pad", {"x"}, {"y"});
  attr_ints(n, "pads", {0, 1, 1, 0});
  attr_float(n, "value", 5.0f);
  attr_string(n, "mode", "constant");
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.nodes[0].inputs.size(), 3u);
  EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[1]), (std::vector<int64_t>{0, 1, 1, 0}));
  EXPECT_EQ(g.value(g.nodes[0].inputs[2]).constant->as<float>()[0], 5.0f);
  EXPECT_EQ(run(g, {1, 2, 3, 4})[0], (std::vector<float>{5, 1, 2, 5, 3, 4, 5, 5, 5}));
}

// Add-6 (and Sub, Mul, Div, Pow before 7) with B [3] broadcast onto A [2, 3, 2] at axis 1:
// B is reshaped to [3, 1] so that numpy broadcasting gives the legacy result.
TEST(OnnxOpset, LegacyBroadcastWithAxisBecomesNumpyBroadcast) {
  OnnxModel m(6);
  m.input("a", TensorProto::FLOAT, {2, 3, 2});
  set_floats(m.initializer("b"), {3}, {10, 20, 30});
  auto& n = m.node("Add", {"a", "b"}, {"y"});
  attr_int(n, "broadcast", 1);
  attr_int(n, "axis", 1);
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  const graph::Node& add = g.nodes.back();  // after the Reshape of B (folded when B is a constant)
  EXPECT_EQ(add.op, "Add");
  EXPECT_EQ(add.find_attr("broadcast"), nullptr);
  EXPECT_EQ(g.value(add.inputs[1]).shape, (graph::Shape{3, 1}));
  EXPECT_EQ(run(g, iota_floats(12))[0], (std::vector<float>{10, 11, 22, 23, 34, 35, 16, 17, 28, 29, 40, 41}));
}

TEST(OnnxOpset, LegacyBroadcastDefaultsToTheTrailingDimsAndNeedsBroadcastForOtherShapes) {
  OnnxModel m(6);
  m.input("a", TensorProto::FLOAT, {2, 2});
  set_floats(m.initializer("b"), {2}, {1, -1});
  attr_int(m.node("Mul", {"a", "b"}, {"y"}), "broadcast", 1);
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.nodes.size(), 1u);  // already numpy's alignment
  EXPECT_EQ(run(g, {1, 2, 3, 4})[0], (std::vector<float>{1, -2, 3, -4}));

  OnnxModel strict(6);
  strict.input("a", TensorProto::FLOAT, {2, 2});
  set_floats(strict.initializer("b"), {2}, {1, -1});
  strict.node("Sub", {"a", "b"}, {"y"});
  strict.output("y");
  try {
    convert_model(strict.proto);
    FAIL() << "Sub-6 broadcast without broadcast = 1";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("without broadcast = 1"), std::string::npos) << e.what();
  }
}

TEST(OnnxOpset, LegacyGemmAndVariadicAndBatchNormConvert) {
  OnnxModel m(6);
  m.input("x", TensorProto::FLOAT, {1, 2});
  set_floats(m.initializer("w"), {2, 2}, {1, 0, 0, 1});
  set_floats(m.initializer("c"), {2}, {0.5f, 0.25f});
  attr_int(m.node("Gemm", {"x", "w", "c"}, {"g"}), "broadcast", 1);
  m.node("Sum", {"g", "x"}, {"y"});
  m.output("y");
  EXPECT_EQ(run(convert_model(m.proto), {1, 2})[0], (std::vector<float>{2.5f, 4.25f}));

  auto batch_norm = [](int64_t is_test, int64_t spatial) {
    OnnxModel bn(6);
    bn.input("x", TensorProto::FLOAT, {1, 2, 1, 1});
    for (const char* name : {"scale", "bias", "mean", "var"}) set_floats(bn.initializer(name), {2}, {1, 1});
    auto& n = bn.node("BatchNormalization", {"x", "scale", "bias", "mean", "var"}, {"y"});
    attr_int(n, "is_test", is_test);
    attr_int(n, "spatial", spatial);
    attr_float(n, "epsilon", 0.0f);
    bn.output("y");
    return bn;
  };
  EXPECT_EQ(run(convert_model(batch_norm(1, 1).proto), {3, 5})[0], (std::vector<float>{3, 5}));  // (x - 1) / 1 + 1
  EXPECT_THROW(convert_model(batch_norm(0, 1).proto), onnx_import::UnsupportedError);
  EXPECT_THROW(convert_model(batch_norm(1, 0).proto), onnx_import::UnsupportedError);
}

// BatchNormalization-15 in training mode: Y from the batch's statistics, the running
// statistics outputs unread; read ones are refused.
TEST(OnnxOpset, TrainingBatchNormWithUnreadStatisticsNormalizesWithTheBatch) {
  const auto model = [](bool read_statistics) {
    OnnxModel m(15);
    m.input("x", TensorProto::FLOAT, {2, 2, 1, 2});
    set_floats(m.initializer("scale"), {2}, {2, 1});
    set_floats(m.initializer("bias"), {2}, {0, 10});
    set_floats(m.initializer("mean"), {2}, {100, 100});  // ignored: training mode uses the batch's
    set_floats(m.initializer("var"), {2}, {100, 100});
    auto& n = m.node("BatchNormalization", {"x", "scale", "bias", "mean", "var"}, {"y", "running_mean", "running_var"});
    attr_int(n, "training_mode", 1);
    attr_float(n, "epsilon", 0.0f);
    m.output("y");
    if (read_statistics) m.output("running_mean");
    return m;
  };
  // Channel 0 holds 1, 3, 5, 7 (mean 4, variance 5), channel 1 holds 2, 2, 2, 6 (mean 3, variance 3).
  const std::vector<float> y = run(convert_model(model(false).proto), {1, 3, 2, 2, 5, 7, 2, 6})[0];
  const std::vector<float> x = {1, 3, 2, 2, 5, 7, 2, 6};
  for (size_t i = 0; i < 8; ++i) {
    const bool c0 = (i / 2) % 2 == 0;
    const double expected = c0 ? 2 * (x[i] - 4) / std::sqrt(5.0) : (x[i] - 3) / std::sqrt(3.0) + 10;
    EXPECT_NEAR(y[i], expected, 1e-5) << i;
  }
  EXPECT_THROW(convert_model(model(true).proto), onnx_import::UnsupportedError);
}

TEST(OnnxOpset, SliceAttributesBecomeConstantInputs) {
  OnnxModel m(9);
  m.input("x", TensorProto::FLOAT, {2, 4});
  auto& n = m.node("Slice", {"x"}, {"y"});
  attr_ints(n, "starts", {1});
  attr_ints(n, "ends", {3});
  attr_ints(n, "axes", {1});
  m.output("y");
  const graph::Graph g = convert_model(m.proto);
  ASSERT_EQ(g.nodes[0].inputs.size(), 4u);
  EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[1]), (std::vector<int64_t>{1}));
  EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[2]), (std::vector<int64_t>{3}));
  EXPECT_EQ(constant_ints(g, g.nodes[0].inputs[3]), (std::vector<int64_t>{1}));
  EXPECT_EQ(run(g, iota_floats(8))[0], (std::vector<float>{1, 2, 5, 6}));
}

// Softmax of each row of `x` viewed as [rows, x.size() / rows].
std::vector<float> softmax_rows(const std::vector<float>& x, size_t rows) {
  const size_t cols = x.size() / rows;
  std::vector<float> y(x.size());
  for (size_t r = 0; r < rows; ++r) {
    double total = 0;
    for (size_t c = 0; c < cols; ++c) total += std::exp(static_cast<double>(x[r * cols + c]));
    for (size_t c = 0; c < cols; ++c) y[r * cols + c] = static_cast<float>(std::exp(static_cast<double>(x[r * cols + c])) / total);
  }
  return y;
}

OnnxModel softmax_model(int64_t opset, const std::vector<int64_t>& dims, std::optional<int64_t> axis) {
  OnnxModel m(opset);
  m.input("x", TensorProto::FLOAT, dims);
  auto& n = m.node("Softmax", {"x"}, {"y"}, "sm");
  if (axis) attr_int(n, "axis", *axis);
  m.output("y");
  return m;
}

TEST(OnnxOpset, Softmax2dBeforeOpset13FlattensAtItsAxis) {
  const std::vector<float> x = iota_floats(12, -1.0f, 0.25f);  // [2, 3, 2]
  const graph::Graph g = convert_model(softmax_model(11, {2, 3, 2}, 1).proto);
  ASSERT_EQ(g.nodes.size(), 3u);
  EXPECT_EQ(g.nodes[0].op, "Flatten");
  EXPECT_EQ(g.nodes[1].op, "Softmax");
  EXPECT_EQ(g.nodes[1].attr_int("axis", -1), 1);
  EXPECT_EQ(g.nodes[2].op, "Reshape");
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");
  EXPECT_EQ(g.value(g.outputs[0]).shape, (graph::Shape{2, 3, 2}));
  EXPECT_TRUE(all_close(run(g, x)[0], softmax_rows(x, 2), 1e-6f, 1e-5f));

  // The opset-11 default axis is 1, not -1.
  const graph::Graph d = convert_model(softmax_model(11, {2, 3, 2}, std::nullopt).proto);
  EXPECT_TRUE(all_close(run(d, x)[0], softmax_rows(x, 2), 1e-6f, 1e-5f));
}

TEST(OnnxOpset, Softmax2dAlongTheLastAxisStaysOneNode) {
  const std::vector<float> x = iota_floats(12, -1.0f, 0.25f);
  for (int64_t axis : {2, -1}) {
    const graph::Graph g = convert_model(softmax_model(11, {2, 3, 2}, axis).proto);
    ASSERT_EQ(g.nodes.size(), 1u);
    EXPECT_EQ(g.nodes[0].attr_int("axis", 0), 2);
    EXPECT_TRUE(all_close(run(g, x)[0], softmax_rows(x, 6), 1e-6f, 1e-5f));
  }
}

TEST(OnnxOpset, SoftmaxFromOpset13WorksAlongOneAxis) {
  // [2, 3] with axis 0: each column is normalized, unlike the flattening opset-11 form.
  const std::vector<float> x = {0, 1, 2, 1, 1, 0};
  const graph::Graph g = convert_model(softmax_model(13, {2, 3}, 0).proto);
  ASSERT_EQ(g.nodes.size(), 1u);
  std::vector<float> expected(6);
  for (size_t c = 0; c < 3; ++c) {
    const double a = std::exp(double{x[c]}), b = std::exp(double{x[3 + c]});
    expected[c] = static_cast<float>(a / (a + b));
    expected[3 + c] = static_cast<float>(b / (a + b));
  }
  EXPECT_TRUE(all_close(run(g, x)[0], expected, 1e-6f, 1e-5f));
}

}  // namespace
}  // namespace omni::testing
