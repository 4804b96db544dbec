#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

TEST(Gather, OnnxExampleAxis0) {
  auto out = OpTest("Gather")
                 .input(Tensor::f32({3, 2}, {1.0f, 1.2f, 2.3f, 3.4f, 4.5f, 5.7f}))
                 .constant(Tensor::i64({2, 2}, {0, 1, 1, 2}))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1.0f, 1.2f, 2.3f, 3.4f, 2.3f, 3.4f, 4.5f, 5.7f}));
}

TEST(Gather, Axis1NegativeIndices) {
  // ONNX's axis-1 example, with index -1 for column 2.
  auto out = OpTest("Gather")
                 .input(Tensor::f32({3, 3}, {1.0f, 1.2f, 1.9f, 2.3f, 3.4f, 3.9f, 4.5f, 5.7f, 5.9f}))
                 .constant(Tensor::i64({1, 2}, {0, -1}))
                 .attr("axis", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{3, 1, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1.0f, 1.9f, 2.3f, 3.9f, 4.5f, 5.9f}));
}

TEST(Gather, NegativeAxisInt32IndicesOddShape) {
  // data[i][j][k] = 100i + 10j + k over [2, 3, 5]; gather k in {4, -5, 2} along axis -1.
  std::vector<int64_t> data;
  for (int64_t i = 0; i < 2; ++i)
    for (int64_t j = 0; j < 3; ++j)
      for (int64_t k = 0; k < 5; ++k) data.push_back(100 * i + 10 * j + k);
  auto out = OpTest("Gather")
                 .input(Tensor::i64({2, 3, 5}, data))
                 .input(Tensor::i32({3}, {4, -5, 2}))
                 .attr("axis", int64_t{-1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3, 3}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{4, 0, 2, 14, 10, 12, 24, 20, 22,  //
                                                            104, 100, 102, 114, 110, 112, 124, 120, 122}));
}

TEST(Gather, ScalarIndexDropsTheAxis) {
  auto out = OpTest("Gather")
                 .input(Tensor::boolean({3, 2}, {true, false, false, false, true, true}))
                 .constant(Tensor::i64({}, {-1}))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 1}));
}

TEST(Gather, OutOfRangeRuntimeIndicesGiveZeroSlices) {
  // Runtime indices are not checked at load; out-of-range ones must neither crash nor read
  // out of bounds: their slices are zeros.
  auto out = OpTest("Gather")
                 .input(Tensor::f32({2, 3}, {1, 2, 3, 4, 5, 6}))
                 .input(Tensor::i64({5}, {2, 3, -4, -1, 1000000000000}))
                 .attr("axis", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 5}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{3, 0, 0, 3, 0, 6, 0, 0, 6, 0}));
  auto rows = OpTest("Gather").input(Tensor::i64({2, 2}, {7, 8, 9, 10})).input(Tensor::i32({2}, {-3, 1})).run();
  EXPECT_EQ(rows[0].values<int64_t>(), (std::vector<int64_t>{0, 0, 9, 10}));
}

TEST(Gather, Rejections) {
  const Tensor data = Tensor::f32({3, 2}, std::vector<float>(6));
  EXPECT_THROW(OpTest("Gather").input(data).constant(Tensor::i64({1}, {3})).build(), Error);   // constant index too big
  EXPECT_THROW(OpTest("Gather").input(data).constant(Tensor::i32({1}, {-4})).build(), Error);  // too small
  EXPECT_THROW(OpTest("Gather").input(data).input(Tensor::f32({1}, {0})).build(), Error);      // float indices
  EXPECT_THROW(OpTest("Gather").input(data).input(Tensor::i64({1}, {0})).attr("axis", int64_t{2}).build(), Error);
  EXPECT_THROW(OpTest("Gather").input(Tensor::f32({}, {1})).input(Tensor::i64({1}, {0})).build(),
               Error);                                        // scalar data
  EXPECT_THROW(OpTest("Gather").input(data).build(), Error);  // arity
}

}  // namespace
}  // namespace omni::testing
