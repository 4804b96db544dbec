// BatchNormalization (inference): hand-computed values and the training-mode rejections.
#include <gtest/gtest.h>

#include <cmath>

#include "op_test.h"

namespace omni::testing {
namespace {

OpTest batch_norm(Shape x_shape, std::vector<float> x, std::vector<float> scale, std::vector<float> bias,
                  std::vector<float> mean, std::vector<float> var) {
  const int64_t c = static_cast<int64_t>(scale.size());
  OpTest t("BatchNormalization");
  t.input(Tensor::f32(std::move(x_shape), x))
      .constant(Tensor::f32({c}, scale))
      .constant(Tensor::f32({c}, bias))
      .constant(Tensor::f32({c}, mean))
      .constant(Tensor::f32({c}, var));
  return t;
}

// epsilon 0 and variances that are exact squares make every value exact by hand:
// channel 0: (x - 1) / 2 * 1 + 0; channel 1: (x - 2) / 0.5 * 2 + 1.
TEST(BatchNormalization, HandComputedPerChannel) {
  auto out = batch_norm({2, 2, 1, 2}, {1, 3, 2, 2.5f, 5, -1, 0, 3}, {1, 2}, {0, 1}, {1, 2}, {4, 0.25f})
                 .attr("epsilon", 0.0f)
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2, 1, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0, 1, 1, 3, 2, -1, -7, 5}));
}

TEST(BatchNormalization, DefaultEpsilonAndMomentumIgnored) {
  const std::vector<float> x = {0.5f, -1.5f, 2.0f};
  auto out = batch_norm({1, 1, 3}, x, {3}, {-1}, {0.25f}, {0.5f}).attr("momentum", 0.1f).run();
  std::vector<float> expected;
  for (float v : x) expected.push_back(static_cast<float>(3.0 * (v - 0.25) / std::sqrt(0.5 + 1e-5) - 1.0));
  EXPECT_TRUE(all_close(out[0].values<float>(), expected));
}

TEST(BatchNormalization, RankTwoInput) {
  auto out = batch_norm({2, 2}, {1, 2, 3, 4}, {1, 1}, {0, 10}, {1, 2}, {1, 1}).attr("epsilon", 0.0f).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0, 10, 2, 12}));
}

TEST(BatchNormalization, RejectsTrainingMode) {
  auto t = batch_norm({1, 1, 2}, {1, 2}, {1}, {0}, {0}, {1}).attr("training_mode", int64_t{1});
  EXPECT_THROW(t.build(), Error);
  EXPECT_THROW(t.build(3), Error);
}

TEST(BatchNormalization, RejectsTrainingOutputsInInference) {
  EXPECT_THROW(batch_norm({1, 1, 2}, {1, 2}, {1}, {0}, {0}, {1}).build(3), Error);
}

TEST(BatchNormalization, RejectsBadShapesAndTypes) {
  EXPECT_THROW(batch_norm({1, 2, 2}, {1, 2, 3, 4}, {1}, {0}, {0}, {1}).build(), Error);  // 1 stat for 2 channels
  EXPECT_THROW(batch_norm({4}, {1, 2, 3, 4}, {1, 1, 1, 1}, {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 1, 1, 1}).build(), Error);
  EXPECT_THROW(OpTest("BatchNormalization")
                   .input(Tensor::f32({1, 1, 2}, {1, 2}))
                   .constant(Tensor::f32({1}, {1}))
                   .constant(Tensor::f32({1}, {0}))
                   .constant(Tensor::f32({1}, {0}))
                   .build(),
               Error);  // input_var missing
  EXPECT_THROW(OpTest("BatchNormalization")
                   .input(Tensor::i64({1, 1, 2}, {1, 2}))
                   .constant(Tensor::f32({1}, {1}))
                   .constant(Tensor::f32({1}, {0}))
                   .constant(Tensor::f32({1}, {0}))
                   .constant(Tensor::f32({1}, {1}))
                   .build(),
               Error);
}

}  // namespace
}  // namespace omni::testing
