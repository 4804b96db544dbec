#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

TEST(Relu, ClampsNegativesToZero) {
  auto out = OpTest("Relu").input(Tensor::f32({2, 2}, {-1.5f, 0.0f, 2.0f, -0.0f})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0.0f, 0.0f, 2.0f, 0.0f}));
}

TEST(Relu, RejectsIntegerInput) {
  EXPECT_THROW(OpTest("Relu").input(Tensor::i64({2}, {1, 2})).build(), Error);
}

}  // namespace
}  // namespace omni::testing
