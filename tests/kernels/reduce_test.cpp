// ReduceSum / ReduceMean / ReduceMax: hand examples, negative axes, keepdims 0/1, ReduceSum's
// axes input and noop_with_empty_axes, and a randomized check against nested loops written here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "op_test.h"

namespace omni::testing {
namespace {

using Ints = std::vector<int64_t>;

// x[i][j] of a [2, 3] tensor: 1 2 3 / 4 5 6.
const std::vector<float> k2x3 = {1, 2, 3, 4, 5, 6};

OpTest reduce_attr(const char* op, Shape shape, std::vector<float> x) {
  OpTest t(op);
  t.input(Tensor::f32(std::move(shape), x));
  return t;
}

TEST(ReduceSum, AxesInputKeepdimsAndNegativeAxes) {
  auto cols = reduce_attr("ReduceSum", {2, 3}, k2x3).constant(Tensor::i64({1}, {0})).run();
  EXPECT_EQ(cols[0].shape, (Shape{1, 3}));
  EXPECT_EQ(cols[0].values<float>(), (std::vector<float>{5, 7, 9}));
  auto rows =
      reduce_attr("ReduceSum", {2, 3}, k2x3).constant(Tensor::i64({1}, {-1})).attr("keepdims", int64_t{0}).run();
  EXPECT_EQ(rows[0].shape, (Shape{2}));
  EXPECT_EQ(rows[0].values<float>(), (std::vector<float>{6, 15}));
}

TEST(ReduceSum, NoAxesReducesAll) {
  auto kept = reduce_attr("ReduceSum", {2, 3}, k2x3).run();
  EXPECT_EQ(kept[0].shape, (Shape{1, 1}));
  EXPECT_EQ(kept[0].values<float>(), (std::vector<float>{21}));
  auto scalar =
      reduce_attr("ReduceSum", {2, 3}, k2x3).constant(Tensor::i64({0}, {})).attr("keepdims", int64_t{0}).run();
  EXPECT_EQ(scalar[0].shape, (Shape{}));
  EXPECT_EQ(scalar[0].values<float>(), (std::vector<float>{21}));
}

TEST(ReduceSum, NoopWithEmptyAxesIsIdentity) {
  auto out = reduce_attr("ReduceSum", {2, 3}, k2x3)
                 .constant(Tensor::i64({0}, {}))
                 .attr("noop_with_empty_axes", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<float>(), k2x3);
}

TEST(ReduceSum, Int64) {
  auto out = OpTest("ReduceSum").input(Tensor::i64({2, 2}, {1, 2, 3, 4})).constant(Tensor::i64({1}, {1})).run();
  EXPECT_EQ(out[0].dtype, DType::kInt64);
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{3, 7}));
}

TEST(ReduceMean, AttributeAxes) {
  auto out = reduce_attr("ReduceMean", {2, 3}, k2x3).attr("axes", Ints{-2}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{2.5f, 3.5f, 4.5f}));
  auto all = reduce_attr("ReduceMean", {2, 3}, k2x3).attr("keepdims", int64_t{0}).run();
  EXPECT_EQ(all[0].shape, (Shape{}));
  EXPECT_EQ(all[0].values<float>(), (std::vector<float>{3.5f}));
}

// ONNX's ReduceMean example: [3, 2, 2] over axis 1.
TEST(ReduceMean, OnnxExample) {
  auto out = reduce_attr("ReduceMean", {3, 2, 2}, {5, 1, 20, 2, 30, 1, 40, 2, 55, 1, 60, 2})
                 .attr("axes", Ints{1})
                 .attr("keepdims", int64_t{0})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{12.5f, 1.5f, 35, 1.5f, 57.5f, 1.5f}));
}

TEST(ReduceMax, AxesAndNaN) {
  auto out = reduce_attr("ReduceMax", {2, 3}, {1, 9, -3, 4, -5, 6}).attr("axes", Ints{1}).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 1}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{9, 6}));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto with_nan = reduce_attr("ReduceMax", {2, 2}, {nan, 1, 2, nan}).attr("axes", Ints{1}).run();
  EXPECT_TRUE(std::isnan(with_nan[0].values<float>()[0]));
  EXPECT_TRUE(std::isnan(with_nan[0].values<float>()[1]));
}

// [2, 3, 4] random input, every axis subset, both keepdims, against explicit nested loops.
TEST(Reduce, EveryAxisSubsetAgainstNestedLoops) {
  const Shape shape = {2, 3, 4};
  const auto x = random_floats(24, 42);
  for (int mask = 0; mask < 8; ++mask) {
    Ints axes;
    for (int d = 0; d < 3; ++d) {
      if (mask & (1 << d)) axes.push_back(d - (d % 2 ? 3 : 0));  // mix positive and negative axes
    }
    if (axes.empty()) continue;  // "all axes" is covered above
    const int64_t n0 = mask & 1 ? 1 : 2, n1 = mask & 2 ? 1 : 3, n2 = mask & 4 ? 1 : 4;
    std::vector<double> sum(static_cast<size_t>(n0 * n1 * n2), 0.0);
    std::vector<float> max(sum.size(), -std::numeric_limits<float>::infinity());
    for (int64_t i = 0; i < 2; ++i)
      for (int64_t j = 0; j < 3; ++j)
        for (int64_t k = 0; k < 4; ++k) {
          const size_t o =
              static_cast<size_t>(((mask & 1 ? 0 : i) * n1 + (mask & 2 ? 0 : j)) * n2 + (mask & 4 ? 0 : k));
          const float v = x[static_cast<size_t>((i * 3 + j) * 4 + k)];
          sum[o] += v;
          max[o] = std::max(max[o], v);
        }
    const double count = 24.0 / static_cast<double>(sum.size());
    std::vector<float> expected_sum, expected_mean;
    for (double s : sum) {
      expected_sum.push_back(static_cast<float>(s));
      expected_mean.push_back(static_cast<float>(s / count));
    }
    for (int64_t keepdims : {0, 1}) {
      Shape expected_shape;
      for (int64_t d : {n0, n1, n2}) expected_shape.push_back(d);
      if (!keepdims) {
        Shape dropped;
        for (int d = 0; d < 3; ++d)
          if (!(mask & (1 << d))) dropped.push_back(shape[d]);
        expected_shape = dropped;
      }
      SCOPED_TRACE("mask " + std::to_string(mask) + " keepdims " + std::to_string(keepdims));
      auto s = reduce_attr("ReduceSum", shape, x)
                   .constant(Tensor::i64({int64_t(axes.size())}, axes))
                   .attr("keepdims", keepdims)
                   .run();
      auto m = reduce_attr("ReduceMean", shape, x).attr("axes", axes).attr("keepdims", keepdims).run();
      auto mx = reduce_attr("ReduceMax", shape, x).attr("axes", axes).attr("keepdims", keepdims).run();
      EXPECT_EQ(s[0].shape, expected_shape);
      EXPECT_EQ(m[0].shape, expected_shape);
      EXPECT_EQ(mx[0].shape, expected_shape);
      EXPECT_TRUE(all_close(s[0].values<float>(), expected_sum));
      EXPECT_TRUE(all_close(m[0].values<float>(), expected_mean));
      EXPECT_EQ(mx[0].values<float>(), max);
    }
  }
}

TEST(Reduce, Rejections) {
  EXPECT_THROW(reduce_attr("ReduceMean", {2, 3}, k2x3).attr("axes", Ints{2}).build(), Error);  // out of range
  EXPECT_THROW(reduce_attr("ReduceMean", {2, 3}, k2x3).attr("axes", Ints{-3}).build(), Error);
  EXPECT_THROW(reduce_attr("ReduceMax", {2, 3}, k2x3).attr("axes", Ints{1, -1}).build(), Error);  // duplicate
  EXPECT_THROW(reduce_attr("ReduceSum", {2, 3}, k2x3).attr("axes", Ints{1}).build(), Error);  // opset-13 form: input
  EXPECT_THROW(reduce_attr("ReduceSum", {2, 3}, k2x3).input(Tensor::i64({1}, {1})).build(),
               Error);  // axes not constant
  EXPECT_THROW(reduce_attr("ReduceMean", {2, 3}, k2x3).constant(Tensor::i64({1}, {1})).build(),
               Error);  // opset-17 form: attribute
  EXPECT_THROW(reduce_attr("ReduceSum", {2, 3}, k2x3).constant(Tensor::f32({1}, {1})).build(), Error);  // float axes
  EXPECT_THROW(OpTest("ReduceMean").input(Tensor::i64({2}, {1, 2})).build(), Error);
  EXPECT_THROW(OpTest("ReduceMax").input(Tensor::u8({2}, {1, 2})).build(), Error);
}

}  // namespace
}  // namespace omni::testing
