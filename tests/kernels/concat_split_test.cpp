#include <gtest/gtest.h>

#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<int64_t> iota64(size_t n, int64_t first = 0) {
  std::vector<int64_t> v(n);
  std::iota(v.begin(), v.end(), first);
  return v;
}

TEST(Concat, TwoDimAxis1) {
  auto out = OpTest("Concat")
                 .input(Tensor::f32({2, 1}, {1, 2}))
                 .input(Tensor::f32({2, 2}, {3, 4, 5, 6}))
                 .attr("axis", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 3, 4, 2, 5, 6}));
}

TEST(Concat, NegativeAxisInt64ThreeInputs) {
  // [2, 1, 1] ++ [2, 1, 2] ++ [2, 1, 3] along axis -1.
  auto out = OpTest("Concat")
                 .input(Tensor::i64({2, 1, 1}, {10, 20}))
                 .input(Tensor::i64({2, 1, 2}, {11, 12, 21, 22}))
                 .input(Tensor::i64({2, 1, 3}, {13, 14, 15, 23, 24, 25}))
                 .attr("axis", int64_t{-1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 1, 6}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{10, 11, 12, 13, 14, 15, 20, 21, 22, 23, 24, 25}));
}

TEST(Concat, Axis0BoolWithConstantAndEmptyInput) {
  auto out = OpTest("Concat")
                 .input(Tensor::boolean({1, 2}, {true, false}))
                 .constant(Tensor::boolean({0, 2}, {}))
                 .constant(Tensor::boolean({2, 2}, {false, true, true, true}))
                 .attr("axis", int64_t{0})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0, 0, 1, 1, 1}));
}

TEST(Concat, OddShapesMiddleAxisMatchIndexLoop) {
  const Shape a{3, 1, 7}, b{3, 5, 7}, c{3, 2, 7};
  const std::vector<float> xa = random_floats(21, 1), xb = random_floats(105, 2), xc = random_floats(42, 3);
  auto out = OpTest("Concat")
                 .input(Tensor::f32(a, xa))
                 .input(Tensor::f32(b, xb))
                 .input(Tensor::f32(c, xc))
                 .attr("axis", int64_t{-2})
                 .run();
  ASSERT_EQ(out[0].shape, (Shape{3, 8, 7}));
  const std::vector<float> y = out[0].values<float>();
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t j = 0; j < 8; ++j) {
      for (int64_t k = 0; k < 7; ++k) {
        const float expected = j < 1   ? xa[(i * 1 + j) * 7 + k]
                               : j < 6 ? xb[(i * 5 + j - 1) * 7 + k]
                                       : xc[(i * 2 + j - 6) * 7 + k];
        ASSERT_EQ(y[(i * 8 + j) * 7 + k], expected) << i << "," << j << "," << k;
      }
    }
  }
}

TEST(Concat, Rejections) {
  const Tensor a = Tensor::f32({2, 3}, std::vector<float>(6));
  EXPECT_THROW(
      OpTest("Concat").input(a).input(Tensor::f32({2, 3, 1}, std::vector<float>(6))).attr("axis", int64_t{0}).build(),
      Error);  // rank mismatch
  EXPECT_THROW(
      OpTest("Concat").input(a).input(Tensor::f32({3, 3}, std::vector<float>(9))).attr("axis", int64_t{1}).build(),
      Error);  // dim mismatch outside the axis
  EXPECT_THROW(OpTest("Concat").input(a).input(Tensor::i64({2, 3}, iota64(6))).attr("axis", int64_t{0}).build(),
               Error);                                                                        // dtype mismatch
  EXPECT_THROW(OpTest("Concat").input(a).input(a).build(), Error);                            // axis is required
  EXPECT_THROW(OpTest("Concat").input(a).input(a).attr("axis", int64_t{2}).build(), Error);   // out of range
  EXPECT_THROW(OpTest("Concat").input(a).input(a).attr("axis", int64_t{-3}).build(), Error);  // out of range
  EXPECT_THROW(OpTest("Concat").input(Tensor::f32({}, {1})).attr("axis", int64_t{0}).build(), Error);  // scalar
}

TEST(Split, EqualPartsDefaultAxis) {
  auto out = OpTest("Split").input(Tensor::f32({6}, {1, 2, 3, 4, 5, 6})).run(3);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 2}));
  EXPECT_EQ(out[1].values<float>(), (std::vector<float>{3, 4}));
  EXPECT_EQ(out[2].values<float>(), (std::vector<float>{5, 6}));
}

TEST(Split, UnevenAlongNegativeAxisInt64) {
  // [2, 7] split [2, 3, 2] along axis -1.
  auto out = OpTest("Split")
                 .input(Tensor::i64({2, 7}, iota64(14)))
                 .constant(Tensor::i64({3}, {2, 3, 2}))
                 .attr("axis", int64_t{-1})
                 .run(3);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{0, 1, 7, 8}));
  EXPECT_EQ(out[1].shape, (Shape{2, 3}));
  EXPECT_EQ(out[1].values<int64_t>(), (std::vector<int64_t>{2, 3, 4, 9, 10, 11}));
  EXPECT_EQ(out[2].shape, (Shape{2, 2}));
  EXPECT_EQ(out[2].values<int64_t>(), (std::vector<int64_t>{5, 6, 12, 13}));
}

TEST(Split, ZeroSizePieceAndBoolData) {
  auto out =
      OpTest("Split").input(Tensor::boolean({3, 1}, {true, false, true})).constant(Tensor::i64({3}, {1, 0, 2})).run(3);
  EXPECT_EQ(out[0].shape, (Shape{1, 1}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1}));
  EXPECT_EQ(out[1].shape, (Shape{0, 1}));
  EXPECT_EQ(out[2].values<uint8_t>(), (std::vector<uint8_t>{0, 1}));
}

TEST(Split, MiddleAxisOddShapeInvertsConcat) {
  const std::vector<float> x = random_floats(3 * 13 * 5, 4);
  auto pieces = OpTest("Split")
                    .input(Tensor::f32({3, 13, 5}, x))
                    .constant(Tensor::i32({3}, {6, 1, 6}))
                    .attr("axis", int64_t{1})
                    .run(3);
  ASSERT_EQ(pieces[1].shape, (Shape{3, 1, 5}));
  // Element (i, j, k) of piece 2 is input (i, 7 + j, k).
  const std::vector<float> last = pieces[2].values<float>();
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t j = 0; j < 6; ++j) {
      for (int64_t k = 0; k < 5; ++k) ASSERT_EQ(last[(i * 6 + j) * 5 + k], x[(i * 13 + 7 + j) * 5 + k]);
    }
  }
  auto joined = OpTest("Concat").input(pieces[0]).input(pieces[1]).input(pieces[2]).attr("axis", int64_t{1}).run();
  EXPECT_EQ(joined[0].values<float>(), x);
}

TEST(Split, Rejections) {
  const Tensor x = Tensor::f32({7}, std::vector<float>(7));
  EXPECT_THROW(OpTest("Split").input(x).build(2), Error);                                        // 7 is not even
  EXPECT_THROW(OpTest("Split").input(x).constant(Tensor::i64({2}, {3, 3})).build(2), Error);     // sum 6 != 7
  EXPECT_THROW(OpTest("Split").input(x).constant(Tensor::i64({2}, {8, -1})).build(2), Error);    // negative piece
  EXPECT_THROW(OpTest("Split").input(x).constant(Tensor::i64({3}, {3, 2, 2})).build(2), Error);  // 3 sizes, 2 outputs
  EXPECT_THROW(OpTest("Split").input(x).input(Tensor::i64({2}, {3, 4})).build(2), Error);        // runtime split
  EXPECT_THROW(OpTest("Split").input(x).attr("axis", int64_t{1}).build(1), Error);               // axis out of range
}

}  // namespace
}  // namespace omni::testing
