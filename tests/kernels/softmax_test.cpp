// Softmax: a hand example, rows summing to 1 along any axis, large inputs, rejections.
#include <gtest/gtest.h>

#include <cmath>

#include "op_test.h"

namespace omni::testing {
namespace {

TEST(Softmax, HandExample) {
  // exp(0), exp(1), exp(2) over their sum 1 + e + e^2 = 11.1073...
  auto out = OpTest("Softmax").input(Tensor::f32({1, 3}, {1, 2, 3})).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 3}));
  EXPECT_TRUE(all_close(out[0].values<float>(), {0.09003057f, 0.24472847f, 0.66524096f}));
}

TEST(Softmax, LargeValuesDoNotOverflow) {
  auto out = OpTest("Softmax").input(Tensor::f32({2}, {1000, 1000})).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0.5f, 0.5f}));
}

// For each axis of a [2, 3, 4] input: outputs along that axis sum to 1, and each equals
// exp(x) / sum(exp(x)) computed here in double without the max shift.
TEST(Softmax, EveryAxisAgainstDirectFormula) {
  const Shape shape = {2, 3, 4};
  const auto x = random_floats(24, 7, -3.0f, 3.0f);
  const int64_t strides[3] = {12, 4, 1};
  for (int64_t axis : {0, 1, 2, -1, -2, -3}) {
    const int64_t a = axis < 0 ? axis + 3 : axis;
    auto out = OpTest("Softmax").input(Tensor::f32(shape, x)).attr("axis", axis).run();
    const auto y = out[0].values<float>();
    EXPECT_EQ(out[0].shape, shape);
    for (int64_t i = 0; i < 24; ++i) {
      const int64_t first = i - (i / strides[a] % shape[a]) * strides[a];  // same position, index 0 on the axis
      double denominator = 0.0, row_sum = 0.0;
      for (int64_t k = 0; k < shape[a]; ++k) {
        denominator += std::exp(double(x[first + k * strides[a]]));
        row_sum += y[first + k * strides[a]];
      }
      EXPECT_NEAR(y[i], std::exp(double(x[i])) / denominator, 1e-6) << "axis " << axis << " index " << i;
      EXPECT_NEAR(row_sum, 1.0, 1e-6) << "axis " << axis << " index " << i;
    }
  }
}

TEST(Softmax, Rejections) {
  EXPECT_THROW(OpTest("Softmax").input(Tensor::f32({2, 3}, std::vector<float>(6))).attr("axis", int64_t{2}).build(),
               Error);
  EXPECT_THROW(OpTest("Softmax").input(Tensor::f32({2, 3}, std::vector<float>(6))).attr("axis", int64_t{-3}).build(),
               Error);
  EXPECT_THROW(OpTest("Softmax").input(Tensor::f32({}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Softmax").input(Tensor::i64({2}, {1, 2})).build(), Error);
}

}  // namespace
}  // namespace omni::testing
