// LayerNormalization against an independent computation (variance as E[x^2] - E[x]^2 in
// double, one normalized row at a time), with and without B, suffix-broadcast Scale, the
// Mean / InvStdDev outputs, and the rejections.
#include <gtest/gtest.h>

#include <cmath>

#include "op_test.h"

namespace omni::testing {
namespace {

struct Expected {
  std::vector<float> y, mean, inv_std;
};

// rows x size input; scale/bias indexed by j % their size (the suffix broadcast).
Expected layer_norm_oracle(const std::vector<float>& x, int64_t rows, int64_t size, const std::vector<float>& scale,
                           const std::vector<float>& bias, double epsilon) {
  Expected e;
  for (int64_t r = 0; r < rows; ++r) {
    double s = 0, s2 = 0;
    for (int64_t j = 0; j < size; ++j) {
      const double v = x[r * size + j];
      s += v;
      s2 += v * v;
    }
    const double mean = s / size, var = s2 / size - mean * mean, inv_std = 1.0 / std::sqrt(var + epsilon);
    e.mean.push_back(static_cast<float>(mean));
    e.inv_std.push_back(static_cast<float>(inv_std));
    for (int64_t j = 0; j < size; ++j) {
      const double b = bias.empty() ? 0.0 : bias[j % bias.size()];
      e.y.push_back(static_cast<float>((x[r * size + j] - mean) * inv_std * scale[j % scale.size()] + b));
    }
  }
  return e;
}

TEST(LayerNormalization, HandExample) {
  // Row (1, 3): mean 2, variance 1 -> (-1, 1) / sqrt(1 + 1e-5).
  auto out = OpTest("LayerNormalization")
                 .input(Tensor::f32({1, 2}, {1, 3}))
                 .constant(Tensor::f32({2}, {1, 1}))
                 .attr("epsilon", 0.0f)
                 .run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{-1, 1}));
}

TEST(LayerNormalization, LastAxisWithBiasAndStatistics) {
  const auto x = random_floats(2 * 3 * 5, 3, -2.0f, 4.0f);
  const auto scale = random_floats(5, 4), bias = random_floats(5, 5);
  auto out = OpTest("LayerNormalization")
                 .input(Tensor::f32({2, 3, 5}, x))
                 .constant(Tensor::f32({5}, scale))
                 .constant(Tensor::f32({5}, bias))
                 .run(3);
  const Expected e = layer_norm_oracle(x, 6, 5, scale, bias, 1e-5);
  EXPECT_EQ(out[0].shape, (Shape{2, 3, 5}));
  EXPECT_EQ(out[1].shape, (Shape{2, 3, 1}));
  EXPECT_EQ(out[2].shape, (Shape{2, 3, 1}));
  EXPECT_TRUE(all_close(out[0].values<float>(), e.y, 1e-5f, 1e-5f));
  EXPECT_TRUE(all_close(out[1].values<float>(), e.mean, 1e-6f, 1e-5f));
  EXPECT_TRUE(all_close(out[2].values<float>(), e.inv_std, 1e-6f, 1e-5f));
}

// axis = 1 normalizes over [3, 4]; Scale [4] broadcasts over the 3, B is omitted.
TEST(LayerNormalization, InnerAxisSuffixScaleNoBias) {
  const auto x = random_floats(2 * 3 * 4, 6);
  const auto scale = random_floats(4, 7);
  auto out = OpTest("LayerNormalization")
                 .input(Tensor::f32({2, 3, 4}, x))
                 .constant(Tensor::f32({4}, scale))
                 .attr("axis", int64_t{1})
                 .attr("epsilon", 1e-3f)
                 .run(2);
  const Expected e = layer_norm_oracle(x, 2, 12, scale, {}, double(1e-3f));
  EXPECT_EQ(out[1].shape, (Shape{2, 1, 1}));
  EXPECT_TRUE(all_close(out[0].values<float>(), e.y, 1e-5f, 1e-5f));
  EXPECT_TRUE(all_close(out[1].values<float>(), e.mean, 1e-6f, 1e-5f));
}

TEST(LayerNormalization, FullScaleAtAxisZeroAndNegativeAxis) {
  const auto x = random_floats(3 * 4, 8), scale = random_floats(12, 9), bias = random_floats(1, 10);
  auto all = OpTest("LayerNormalization")
                 .input(Tensor::f32({3, 4}, x))
                 .constant(Tensor::f32({3, 4}, scale))
                 .constant(Tensor::f32({1}, bias))
                 .attr("axis", int64_t{-2})
                 .run();
  EXPECT_TRUE(all_close(all[0].values<float>(), layer_norm_oracle(x, 1, 12, scale, bias, 1e-5).y, 1e-5f, 1e-5f));
}

TEST(LayerNormalization, Rejections) {
  auto op = [](Shape scale_shape) {
    OpTest t("LayerNormalization");
    t.input(Tensor::f32({2, 3, 4}, std::vector<float>(24)))
        .constant(Tensor::f32(scale_shape, std::vector<float>(size_t(graph::numel(scale_shape)), 1.0f)));
    return t;
  };
  EXPECT_THROW(op({3}).build(), Error);                              // not a suffix of [4]
  EXPECT_THROW(op({3, 1}).attr("axis", int64_t{1}).build(), Error);  // broadcast inside: unsupported
  EXPECT_THROW(op({4}).attr("axis", int64_t{3}).build(), Error);     // axis out of range
  EXPECT_THROW(op({4}).attr("stash_type", int64_t{0}).build(), Error);
  EXPECT_THROW(op({4}).constant(Tensor::f32({2}, {0, 0})).build(), Error);  // bias shape
  EXPECT_THROW(op({4}).build(4), Error);                                    // a fourth output
  EXPECT_THROW(OpTest("LayerNormalization").input(Tensor::f32({4}, std::vector<float>(4))).build(), Error);  // no Scale
  EXPECT_THROW(OpTest("LayerNormalization").input(Tensor::i64({2}, {1, 2})).constant(Tensor::f32({2}, {1, 1})).build(),
               Error);
}

}  // namespace
}  // namespace omni::testing
