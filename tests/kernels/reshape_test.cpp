// Reshape, Flatten, Squeeze, Unsqueeze: the bytes stay, the shape changes.
#include <gtest/gtest.h>

#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<float> iota_f(size_t n) {
  std::vector<float> v(n);
  std::iota(v.begin(), v.end(), 0.0f);
  return v;
}

Shape reshape_shape(const Shape& in, const std::vector<int64_t>& shape, int64_t allowzero = 0) {
  auto g = OpTest("Reshape")
               .input(Tensor::f32(in, std::vector<float>(static_cast<size_t>(graph::numel(in)))))
               .constant(Tensor::i64({static_cast<int64_t>(shape.size())}, shape))
               .attr("allowzero", allowzero)
               .build();
  return g.value(g.outputs[0]).shape;
}

TEST(Reshape, ZeroCopiesDimAndMinusOneInfers) {
  auto out = OpTest("Reshape").input(Tensor::f32({2, 3, 4}, iota_f(24))).constant(Tensor::i64({3}, {4, 0, -1})).run();
  EXPECT_EQ(out[0].shape, (Shape{4, 3, 2}));
  EXPECT_EQ(out[0].values<float>(), iota_f(24));
}

TEST(Reshape, OnnxDocShapes) {
  EXPECT_EQ(reshape_shape({2, 3, 4}, {4, 2, 3}), (Shape{4, 2, 3}));         // reordered_all_dims
  EXPECT_EQ(reshape_shape({2, 3, 4}, {2, 12}), (Shape{2, 12}));             // reduced_dims
  EXPECT_EQ(reshape_shape({2, 3, 4}, {2, 3, 2, 2}), (Shape{2, 3, 2, 2}));   // extended_dims
  EXPECT_EQ(reshape_shape({2, 3, 4}, {24}), (Shape{24}));                   // one_dim
  EXPECT_EQ(reshape_shape({2, 3, 4}, {2, -1, 2}), (Shape{2, 6, 2}));        // negative_dim
  EXPECT_EQ(reshape_shape({2, 3, 4}, {-1, 2, 3, 4}), (Shape{1, 2, 3, 4}));  // negative_extended_dims
  EXPECT_EQ(reshape_shape({2, 3, 4}, {2, 0, 4, 1}), (Shape{2, 3, 4, 1}));   // zero_dim
  EXPECT_EQ(reshape_shape({2, 3, 4}, {2, 0, 1, -1}), (Shape{2, 3, 1, 4}));  // zero_and_negative_dim
}

TEST(Reshape, AllowZeroKeepsLiteralZero) {
  // ONNX reshape_allowzero_reordered: [0, 3, 4] to [3, 4, 0].
  EXPECT_EQ(reshape_shape({0, 3, 4}, {3, 4, 0}, 1), (Shape{3, 4, 0}));
  // Without allowzero the 0 copies input dim 2.
  EXPECT_EQ(reshape_shape({1, 3, 4}, {3, 1, 0}), (Shape{3, 1, 4}));
}

TEST(Reshape, ToScalarAndInt32ShapeAndBoolData) {
  auto s = OpTest("Reshape").input(Tensor::i64({1, 1}, {-7})).constant(Tensor::i64({0}, {})).run();
  EXPECT_EQ(s[0].shape, Shape{});
  EXPECT_EQ(s[0].values<int64_t>(), (std::vector<int64_t>{-7}));
  auto b = OpTest("Reshape")
               .input(Tensor::boolean({2, 3}, {true, false, true, true, false, false}))
               .constant(Tensor::i32({2}, {3, -1}))
               .run();
  EXPECT_EQ(b[0].shape, (Shape{3, 2}));
  EXPECT_EQ(b[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0, 1, 1, 0, 0}));
}

TEST(Reshape, Rejections) {
  auto reshape = [](Shape in, std::vector<int64_t> shape, int64_t allowzero = 0) {
    return OpTest("Reshape")
        .input(Tensor::f32(in, std::vector<float>(static_cast<size_t>(graph::numel(in)))))
        .constant(Tensor::i64({static_cast<int64_t>(shape.size())}, shape))
        .attr("allowzero", allowzero);
  };
  EXPECT_THROW(reshape({2, 3}, {4, 2}).build(), Error);      // size mismatch
  EXPECT_THROW(reshape({2, 3}, {-1, -1}).build(), Error);    // two -1s
  EXPECT_THROW(reshape({2, 3}, {4, -1}).build(), Error);     // 6 does not divide by 4
  EXPECT_THROW(reshape({2, 3}, {-2, 3}).build(), Error);     // invalid negative dim
  EXPECT_THROW(reshape({6}, {2, 0}).build(), Error);         // 0 copies a dim the input lacks
  EXPECT_THROW(reshape({0, 3}, {0, -1}, 1).build(), Error);  // allowzero with 0 and -1
  EXPECT_THROW(reshape({0, 3}, {0, -1}).build(), Error);     // -1 next to an empty dim
  EXPECT_THROW(reshape({2, 3}, {6}, 2).build(), Error);      // allowzero not 0/1
  EXPECT_THROW(OpTest("Reshape").input(Tensor::f32({2}, {1, 2})).input(Tensor::i64({1}, {2})).build(),
               Error);  // runtime shape
  EXPECT_THROW(OpTest("Reshape").input(Tensor::f32({2}, {1, 2})).constant(Tensor::f32({1}, {2})).build(),
               Error);  // float shape
  EXPECT_THROW(OpTest("Reshape").input(Tensor::f32({2}, {1, 2})).constant(Tensor::i64({1, 1}, {2})).build(),
               Error);                                                             // 2-D shape
  EXPECT_THROW(OpTest("Reshape").input(Tensor::f32({2}, {1, 2})).build(), Error);  // arity
}

Shape flatten_shape(const Shape& in, int64_t axis) {
  auto g = OpTest("Flatten")
               .input(Tensor::f32(in, std::vector<float>(static_cast<size_t>(graph::numel(in)))))
               .attr("axis", axis)
               .build();
  return g.value(g.outputs[0]).shape;
}

TEST(Flatten, AxesIncludingNegativeAndRank) {
  const Shape in{2, 3, 4, 5};
  EXPECT_EQ(flatten_shape(in, 0), (Shape{1, 120}));
  EXPECT_EQ(flatten_shape(in, 1), (Shape{2, 60}));
  EXPECT_EQ(flatten_shape(in, 2), (Shape{6, 20}));
  EXPECT_EQ(flatten_shape(in, 4), (Shape{120, 1}));
  EXPECT_EQ(flatten_shape(in, -1), (Shape{24, 5}));
  EXPECT_EQ(flatten_shape(in, -4), (Shape{1, 120}));
  EXPECT_THROW(flatten_shape(in, 5), Error);
  EXPECT_THROW(flatten_shape(in, -5), Error);
}

TEST(Flatten, DefaultAxisCopiesData) {
  auto out = OpTest("Flatten").input(Tensor::i64({2, 1, 3}, {1, 2, 3, 4, 5, 6})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{1, 2, 3, 4, 5, 6}));
  auto scalar = OpTest("Flatten").input(Tensor::f32({}, {3.0f})).attr("axis", int64_t{0}).run();
  EXPECT_EQ(scalar[0].shape, (Shape{1, 1}));
}

TEST(Squeeze, AllOnesWithoutAxes) {
  auto out = OpTest("Squeeze").input(Tensor::f32({1, 3, 1, 2}, iota_f(6))).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2}));
  EXPECT_EQ(out[0].values<float>(), iota_f(6));
  auto all = OpTest("Squeeze").input(Tensor::f32({1, 1}, {5.0f})).run();
  EXPECT_EQ(all[0].shape, Shape{});
  auto empty_axes = OpTest("Squeeze").input(Tensor::f32({1, 3}, iota_f(3))).constant(Tensor::i64({0}, {})).run();
  EXPECT_EQ(empty_axes[0].shape, (Shape{3}));
}

TEST(Squeeze, ListedAxesIncludingNegative) {
  auto out = OpTest("Squeeze")
                 .input(Tensor::boolean({1, 3, 1, 2}, {true, false, true, false, false, true}))
                 .constant(Tensor::i64({1}, {-2}))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 3, 2}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0, 1, 0, 0, 1}));
  auto two = OpTest("Squeeze").input(Tensor::f32({1, 3, 1, 2}, iota_f(6))).constant(Tensor::i64({2}, {2, 0})).run();
  EXPECT_EQ(two[0].shape, (Shape{3, 2}));
}

TEST(Squeeze, Rejections) {
  auto squeeze = [](std::vector<int64_t> axes) {
    return OpTest("Squeeze")
        .input(Tensor::f32({1, 3, 1}, iota_f(3)))
        .constant(Tensor::i64({static_cast<int64_t>(axes.size())}, axes));
  };
  EXPECT_THROW(squeeze({1}).build(), Error);      // dim 3 is not 1
  EXPECT_THROW(squeeze({0, -3}).build(), Error);  // the same axis twice
  EXPECT_THROW(squeeze({3}).build(), Error);      // out of range
  EXPECT_THROW(OpTest("Squeeze").input(Tensor::f32({1, 3}, iota_f(3))).input(Tensor::i64({1}, {0})).build(), Error);
}

TEST(Unsqueeze, InsertsOnesIncludingNegativeAndUnsorted) {
  auto out =
      OpTest("Unsqueeze").input(Tensor::i64({3, 2}, {1, 2, 3, 4, 5, 6})).constant(Tensor::i64({2}, {0, -1})).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 3, 2, 1}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{1, 2, 3, 4, 5, 6}));
  // ONNX unsqueeze_unsorted_axes: [3, 4, 5] with axes [5, 4, 2] gives [3, 4, 1, 5, 1, 1].
  auto g = OpTest("Unsqueeze").input(Tensor::f32({3, 4, 5}, iota_f(60))).constant(Tensor::i64({3}, {5, 4, 2})).build();
  EXPECT_EQ(g.value(g.outputs[0]).shape, (Shape{3, 4, 1, 5, 1, 1}));
  auto scalar = OpTest("Unsqueeze").input(Tensor::f32({}, {2.0f})).constant(Tensor::i64({1}, {0})).run();
  EXPECT_EQ(scalar[0].shape, (Shape{1}));
}

TEST(Unsqueeze, Rejections) {
  auto unsqueeze = [](std::vector<int64_t> axes) {
    return OpTest("Unsqueeze")
        .input(Tensor::f32({3, 2}, iota_f(6)))
        .constant(Tensor::i64({static_cast<int64_t>(axes.size())}, axes));
  };
  EXPECT_THROW(unsqueeze({3}).build(), Error);  // output rank is 3
  EXPECT_THROW(unsqueeze({-4}).build(), Error);
  EXPECT_THROW(unsqueeze({1, 1}).build(), Error);   // repeated
  EXPECT_THROW(unsqueeze({0, -4}).build(), Error);  // the same axis of the rank-4 output
  EXPECT_THROW(OpTest("Unsqueeze").input(Tensor::f32({2}, {1, 2})).build(), Error);  // axes is required
}

}  // namespace
}  // namespace omni::testing
