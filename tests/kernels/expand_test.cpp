#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

Tensor ints(const std::vector<int64_t>& v) { return Tensor::i64({static_cast<int64_t>(v.size())}, v); }

TEST(Expand, OnnxDimChanged) {
  // [3, 1] to [2, 1, 6]: out[i][j][k] = x[j].
  auto out = OpTest("Expand").input(Tensor::f32({3, 1}, {1, 2, 3})).constant(ints({2, 1, 6})).run();
  ASSERT_EQ(out[0].shape, (Shape{2, 3, 6}));
  std::vector<float> expected;
  for (int i = 0; i < 2; ++i)
    for (float v : {1.0f, 2.0f, 3.0f})
      for (int k = 0; k < 6; ++k) expected.push_back(v);
  EXPECT_EQ(out[0].values<float>(), expected);
}

TEST(Expand, OnnxDimUnchangedInt64) {
  // [3, 1] to [3, 4].
  auto out = OpTest("Expand").input(Tensor::i64({3, 1}, {7, 8, 9})).constant(ints({3, 4})).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 4}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{7, 7, 7, 7, 8, 8, 8, 8, 9, 9, 9, 9}));
}

TEST(Expand, BroadcastsBothWays) {
  // A 1 in `shape` keeps the input's dim; a shorter `shape` aligns right.
  auto keep = OpTest("Expand").input(Tensor::f32({2, 3}, {1, 2, 3, 4, 5, 6})).constant(ints({1, 1})).run();
  EXPECT_EQ(keep[0].shape, (Shape{2, 3}));
  EXPECT_EQ(keep[0].values<float>(), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  // [1, 3] against [2, 1] gives [2, 3]: a row repeated.
  auto both = OpTest("Expand").input(Tensor::f32({1, 3}, {1, 2, 3})).constant(ints({2, 1})).run();
  EXPECT_EQ(both[0].shape, (Shape{2, 3}));
  EXPECT_EQ(both[0].values<float>(), (std::vector<float>{1, 2, 3, 1, 2, 3}));
  auto shorter = OpTest("Expand").input(Tensor::f32({2, 1, 1}, {5, 6})).constant(ints({3})).run();
  EXPECT_EQ(shorter[0].shape, (Shape{2, 1, 3}));
  EXPECT_EQ(shorter[0].values<float>(), (std::vector<float>{5, 5, 5, 6, 6, 6}));
}

TEST(Expand, OddShapeInnerBroadcastMatchesIndexLoop) {
  // [7, 1, 5] to [3, 7, 13, 5]: the middle dim and a new leading dim repeat.
  const std::vector<float> x = random_floats(35, 5);
  auto out = OpTest("Expand").input(Tensor::f32({7, 1, 5}, x)).constant(ints({3, 1, 13, 1})).run();
  ASSERT_EQ(out[0].shape, (Shape{3, 7, 13, 5}));
  const std::vector<float> y = out[0].values<float>();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 7; ++b)
      for (int c = 0; c < 13; ++c)
        for (int d = 0; d < 5; ++d) ASSERT_EQ(y[((a * 7 + b) * 13 + c) * 5 + d], x[b * 5 + d]);
}

TEST(Expand, ScalarAndBool) {
  auto out = OpTest("Expand").input(Tensor::boolean({}, {true})).constant(ints({2, 2})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 1, 1, 1}));
  auto empty = OpTest("Expand").input(Tensor::f32({1, 2}, {1, 2})).constant(ints({0, 1})).run();
  EXPECT_EQ(empty[0].shape, (Shape{0, 2}));
}

TEST(Expand, Rejections) {
  const Tensor x = Tensor::f32({3, 2}, std::vector<float>(6));
  EXPECT_THROW(OpTest("Expand").input(x).constant(ints({4})).build(), Error);                    // 2 vs 4
  EXPECT_THROW(OpTest("Expand").input(x).constant(ints({2, 2})).build(), Error);                 // 3 vs 2
  EXPECT_THROW(OpTest("Expand").input(x).constant(ints({-1, 2})).build(), Error);                // negative dim
  EXPECT_THROW(OpTest("Expand").input(x).input(ints({3, 2})).build(), Error);                    // runtime shape
  EXPECT_THROW(OpTest("Expand").input(x).constant(Tensor::i64({1, 2}, {3, 2})).build(), Error);  // 2-D shape
}

}  // namespace
}  // namespace omni::testing
