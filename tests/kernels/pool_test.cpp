// Pooling: ONNX backend examples, hand-computed pads / ceil_mode / count_include_pad cases,
// a randomized 2-D check against a naive loop written here, and the rejections.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<float> iota(size_t n, float start) {
  std::vector<float> v(n);
  std::iota(v.begin(), v.end(), start);
  return v;
}

using Ints = std::vector<int64_t>;

OpTest pool(const char* op, Shape shape, std::vector<float> x, Ints kernel) {
  OpTest t(op);
  t.input(Tensor::f32(std::move(shape), x)).attr("kernel_shape", kernel);
  return t;
}

TEST(MaxPool, Default2x2Stride2) {
  auto out = pool("MaxPool", {1, 1, 4, 4}, iota(16, 1), {2, 2}).attr("strides", Ints{2, 2}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{6, 8, 14, 16}));
}

// ONNX backend test_maxpool_2d_ceil / test_averagepool_2d_ceil: 4x4 input 1..16, 3x3 kernel, stride 2.
TEST(MaxPool, OnnxCeilMode) {
  auto ceil = pool("MaxPool", {1, 1, 4, 4}, iota(16, 1), {3, 3})
                  .attr("strides", Ints{2, 2})
                  .attr("ceil_mode", int64_t{1})
                  .run();
  EXPECT_EQ(ceil[0].shape, (Shape{1, 1, 2, 2}));
  EXPECT_EQ(ceil[0].values<float>(), (std::vector<float>{11, 12, 15, 16}));
  auto floor = pool("MaxPool", {1, 1, 4, 4}, iota(16, 1), {3, 3}).attr("strides", Ints{2, 2}).run();
  EXPECT_EQ(floor[0].shape, (Shape{1, 1, 1, 1}));
  EXPECT_EQ(floor[0].values<float>(), (std::vector<float>{11}));
}

TEST(AveragePool, OnnxCeilMode) {
  auto out = pool("AveragePool", {1, 1, 4, 4}, iota(16, 1), {3, 3})
                 .attr("strides", Ints{2, 2})
                 .attr("ceil_mode", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{6, 7.5f, 12, 13.5f}));
}

// 1-D [1..5], kernel 2, stride 2, ceil_mode: the third window covers x[4] and a position past
// the input; it averages x[4] alone even with count_include_pad (past the padding, not padding).
TEST(AveragePool, CeilModePartialWindow) {
  for (int64_t include_pad : {0, 1}) {
    auto out = pool("AveragePool", {1, 1, 5}, {1, 2, 3, 4, 5}, {2})
                   .attr("strides", Ints{2})
                   .attr("ceil_mode", int64_t{1})
                   .attr("count_include_pad", include_pad)
                   .run();
    EXPECT_EQ(out[0].shape, (Shape{1, 1, 3}));
    EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1.5f, 3.5f, 5}));
  }
}

// [1, 2, 3, 4], kernel 2, stride 2, pads (0, 1), ceil_mode: ceil gives 3 windows, but the third
// would start at 4, inside the end padding, so it is dropped (PyTorch's and ONNX's rule).
TEST(MaxPool, CeilModeDropsWindowStartingInEndPadding) {
  auto out = pool("MaxPool", {1, 1, 4}, {1, 2, 3, 4}, {2})
                 .attr("strides", Ints{2})
                 .attr("pads", Ints{0, 1})
                 .attr("ceil_mode", int64_t{1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{2, 4}));
}

// 3x3 input 1..9, 2x2 kernel, stride 1, pads 1 on every side: a 4x4 output whose corners see
// one input element, edges two, the middle four.
TEST(AveragePool, PadsWithAndWithoutCountIncludePad) {
  auto run = [](int64_t include_pad) {
    return pool("AveragePool", {1, 1, 3, 3}, iota(9, 1), {2, 2})
        .attr("pads", Ints{1, 1, 1, 1})
        .attr("count_include_pad", include_pad)
        .run()[0];
  };
  auto exclude = run(0);
  EXPECT_EQ(exclude.shape, (Shape{1, 1, 4, 4}));
  EXPECT_TRUE(all_close(exclude.values<float>(), {1, 1.5f, 2.5f, 3,  //
                                                  2.5f, 3, 4, 4.5f,  //
                                                  5.5f, 6, 7, 7.5f,  //
                                                  7, 7.5f, 8.5f, 9}));
  auto include = run(1);
  EXPECT_TRUE(all_close(include.values<float>(), {0.25f, 0.75f, 1.25f, 0.75f,  //
                                                  1.25f, 3, 4, 2.25f,          //
                                                  2.75f, 6, 7, 3.75f,          //
                                                  1.75f, 3.75f, 4.25f, 2.25f}));
}

TEST(MaxPool, PadsAreIgnoredNotZero) {
  auto out = pool("MaxPool", {1, 1, 2, 2}, {-1, -2, -3, -4}, {2, 2}).attr("pads", Ints{1, 1, 1, 1}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{-1, -1, -2, -1, -1, -2, -3, -3, -4}));
}

// ONNX backend test_maxpool_2d_precomputed_same_upper / test_averagepool_2d_precomputed_same_upper.
TEST(MaxPool, OnnxSameUpper) {
  auto out = pool("MaxPool", {1, 1, 5, 5}, iota(25, 1), {3, 3})
                 .attr("strides", Ints{2, 2})
                 .attr("auto_pad", std::string("SAME_UPPER"))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{7, 9, 10, 17, 19, 20, 22, 24, 25}));
}

TEST(AveragePool, OnnxSameUpper) {
  auto out = pool("AveragePool", {1, 1, 5, 5}, iota(25, 1), {3, 3})
                 .attr("strides", Ints{2, 2})
                 .attr("auto_pad", std::string("SAME_UPPER"))
                 .run();
  EXPECT_TRUE(all_close(out[0].values<float>(), {4, 5.5f, 7, 11.5f, 13, 14.5f, 19, 20.5f, 22}));
}

// An even kernel on odd sizes: the one pad goes to the end (UPPER) or the start (LOWER).
TEST(MaxPool, SameUpperAndLowerOddSize) {
  auto run = [](const char* mode) {
    return pool("MaxPool", {1, 1, 5}, {5, 1, 4, 2, 3}, {2}).attr("auto_pad", std::string(mode)).run()[0];
  };
  auto upper = run("SAME_UPPER");
  EXPECT_EQ(upper.shape, (Shape{1, 1, 5}));
  EXPECT_EQ(upper.values<float>(), (std::vector<float>{5, 4, 4, 3, 3}));
  EXPECT_EQ(run("SAME_LOWER").values<float>(), (std::vector<float>{5, 5, 4, 4, 3}));
}

// ONNX backend test_maxpool_2d_dilations.
TEST(MaxPool, OnnxDilations) {
  auto out = pool("MaxPool", {1, 1, 4, 4}, iota(16, 1), {2, 2}).attr("dilations", Ints{2, 2}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{11, 12, 15, 16}));
}

TEST(MaxPool, ThreeDimensionalAndPerChannel) {
  auto out = pool("MaxPool", {1, 2, 2, 2, 2}, iota(16, 1), {2, 2, 2}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 2, 1, 1, 1}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{8, 16}));
}

TEST(MaxPool, PropagatesNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto out = pool("MaxPool", {1, 1, 4}, {nan, 1, 2, nan}, {2}).attr("strides", Ints{2}).run();
  auto v = out[0].values<float>();
  EXPECT_TRUE(std::isnan(v[0]));
  EXPECT_TRUE(std::isnan(v[1]));
}

TEST(MaxPool, SmallIntegerTypes) {
  // uint8 (ONNX backend test_maxpool_2d_uint8's shape of problem): 2x2 windows, stride 2.
  auto u8 = OpTest("MaxPool")
                .input(Tensor::u8({1, 1, 2, 4}, {1, 200, 3, 4, 255, 0, 7, 8}))
                .attr("kernel_shape", Ints{2, 2})
                .attr("strides", Ints{2, 2})
                .run();
  EXPECT_EQ(u8[0].dtype, DType::kUInt8);
  EXPECT_EQ(u8[0].shape, (Shape{1, 1, 1, 2}));
  EXPECT_EQ(u8[0].values<uint8_t>(), (std::vector<uint8_t>{255, 8}));
  // int8 with padding: padding is ignored, not 0, so all-negative windows stay negative.
  auto i8 = OpTest("MaxPool")
                .input(Tensor::of<int8_t>({1, 1, 3}, {-128, -5, -7}))
                .attr("kernel_shape", Ints{2})
                .attr("pads", Ints{1, 1})
                .run();
  EXPECT_EQ(i8[0].dtype, DType::kInt8);
  EXPECT_EQ(i8[0].values<int8_t>(), (std::vector<int8_t>{-128, -5, -5, -7}));
}

TEST(MaxPool, WideIntegerTypes) {
  constexpr int64_t kBig = (int64_t{1} << 60) + 1;  // not exact in float: must not go through it
  auto i64 = OpTest("MaxPool").input(Tensor::i64({1, 2, 2}, {kBig, kBig - 1, -kBig, -kBig - 1})).attr("kernel_shape", Ints{2}).run();
  EXPECT_EQ(i64[0].dtype, DType::kInt64);
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{kBig, -kBig}));
  auto i32 = OpTest("MaxPool").input(Tensor::i32({1, 1, 3}, {-9, 4, 2})).attr("kernel_shape", Ints{2}).run();
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{4, 4}));
}

// ONNX backend test_maxpool_with_argmax_2d_precomputed_pads: 5x5 input 1..25, 5x5 kernel, pads 2.
TEST(MaxPoolIndices, OnnxPrecomputedPads) {
  auto out = pool("MaxPool", {1, 1, 5, 5}, iota(25, 1), {5, 5}).attr("pads", Ints{2, 2, 2, 2}).run(2);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{13, 14, 15, 15, 15, 18, 19, 20, 20, 20, 23, 24, 25, 25, 25,
                                                         23, 24, 25, 25, 25, 23, 24, 25, 25, 25}));
  EXPECT_EQ(out[1].dtype, DType::kInt64);
  EXPECT_EQ(out[1].shape, (Shape{1, 1, 5, 5}));
  EXPECT_EQ(out[1].values<int64_t>(), (std::vector<int64_t>{12, 13, 14, 14, 14, 17, 18, 19, 19, 19, 22, 23, 24, 24, 24,
                                                             22, 23, 24, 24, 24, 22, 23, 24, 24, 24}));
}

// ONNX backend test_maxpool_with_argmax_2d_precomputed_strides: storage_order 1 numbers the
// elements column by column (h + w * H).
TEST(MaxPoolIndices, OnnxColumnMajor) {
  auto out = pool("MaxPool", {1, 1, 5, 5}, iota(25, 1), {2, 2})
                 .attr("strides", Ints{2, 2})
                 .attr("storage_order", int64_t{1})
                 .run(2);
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{7, 9, 17, 19}));
  EXPECT_EQ(out[1].values<int64_t>(), (std::vector<int64_t>{6, 16, 8, 18}));
}

// Indices count across N and C: plane p's elements start at p * (spatial size).
TEST(MaxPoolIndices, BatchAndChannelsOneDimensional) {
  for (int64_t order : {0, 1}) {  // the same for one spatial dim
    auto out = OpTest("MaxPool")
                   .input(Tensor::of<int8_t>({2, 1, 4}, {1, 3, 2, 0, 5, 4, 7, 6}))
                   .attr("kernel_shape", Ints{2})
                   .attr("strides", Ints{2})
                   .attr("storage_order", order)
                   .run(2);
    EXPECT_EQ(out[0].values<int8_t>(), (std::vector<int8_t>{3, 2, 5, 7}));
    EXPECT_EQ(out[1].values<int64_t>(), (std::vector<int64_t>{1, 2, 4, 6}));
  }
}

// 3-D: X [1, 2, D=2, H=2, W=3], one window per channel. Channel 0's max sits at (d, h, w) =
// (1, 0, 2): row-major (d*H + h)*W + w = 8, column-major d + D*(h + H*w) = 9. Channel 1's at
// (0, 1, 1): 12 + 4 = 16 and 12 + 6 = 18.
TEST(MaxPoolIndices, ThreeDimensionalBothOrders) {
  std::vector<float> x(24, 0.0f);
  x[8] = 9;
  x[12 + 4] = 5;
  for (int64_t order : {0, 1}) {
    auto out = pool("MaxPool", {1, 2, 2, 2, 3}, x, {2, 2, 3}).attr("storage_order", order).run(2);
    EXPECT_EQ(out[0].values<float>(), (std::vector<float>{9, 5}));
    EXPECT_EQ(out[1].values<int64_t>(), order == 0 ? (std::vector<int64_t>{8, 16}) : (std::vector<int64_t>{9, 18}));
  }
}

// On ties the first element in row-major window order wins (ONNX's reference), in either
// storage order; NaN wins over numbers, its first occurrence.
TEST(MaxPoolIndices, TiesAndNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int64_t order : {0, 1}) {
    auto ties = pool("MaxPool", {1, 1, 2, 2}, {4, 4, 4, 4}, {2, 2}).attr("storage_order", order).run(2);
    EXPECT_EQ(ties[1].values<int64_t>(), (std::vector<int64_t>{0}));
  }
  auto out = pool("MaxPool", {1, 1, 4}, {1, nan, 9, nan}, {4}).run(2);
  EXPECT_TRUE(std::isnan(out[0].values<float>()[0]));
  EXPECT_EQ(out[1].values<int64_t>(), (std::vector<int64_t>{1}));
}

// Naive 2-D pooling written here: candidates gathered into a list, then max or mean.
TEST(Pool, RandomizedAgainstNaive) {
  struct Case {
    int64_t h, w, kh, kw, sh, sw, pt, pl, pb, pr, ceil, include_pad;
  };
  const std::vector<Case> cases = {{7, 9, 3, 3, 2, 2, 1, 1, 1, 1, 0, 0},
                                   {13, 6, 2, 3, 3, 2, 0, 1, 1, 2, 1, 1},
                                   {5, 5, 5, 5, 1, 1, 0, 0, 0, 0, 0, 0},
                                   {8, 11, 3, 2, 2, 3, 2, 1, 0, 1, 1, 0}};
  uint32_t seed = 5;
  for (const Case& p : cases) {
    const int64_t channels = 3;
    const auto x = random_floats(static_cast<size_t>(channels * p.h * p.w), seed++);
    auto out_size = [&](int64_t in, int64_t k, int64_t s, int64_t b, int64_t e) {
      const int64_t span = in + b + e - k;
      int64_t o = (p.ceil ? (span + s - 1) / s : span / s) + 1;
      if (p.ceil && (o - 1) * s - b >= in) --o;
      return o;
    };
    const int64_t oh = out_size(p.h, p.kh, p.sh, p.pt, p.pb), ow = out_size(p.w, p.kw, p.sw, p.pl, p.pr);
    std::vector<float> expected_max, expected_avg;
    std::vector<int64_t> expected_index;  // of the first max, in the flattened X
    for (int64_t c = 0; c < channels; ++c)
      for (int64_t i = 0; i < oh; ++i)
        for (int64_t j = 0; j < ow; ++j) {
          std::vector<float> seen;
          std::vector<int64_t> seen_at;
          int64_t padded_taps = 0;
          for (int64_t r = i * p.sh - p.pt; r < i * p.sh - p.pt + p.kh; ++r)
            for (int64_t q = j * p.sw - p.pl; q < j * p.sw - p.pl + p.kw; ++q) {
              if (r < p.h + p.pb && q < p.w + p.pr) ++padded_taps;
              if (r >= 0 && r < p.h && q >= 0 && q < p.w) {
                seen.push_back(x[(c * p.h + r) * p.w + q]);
                seen_at.push_back((c * p.h + r) * p.w + q);
              }
            }
          const auto max_it = std::max_element(seen.begin(), seen.end());  // the first max
          expected_max.push_back(*max_it);
          expected_index.push_back(seen_at[static_cast<size_t>(max_it - seen.begin())]);
          const double sum = std::accumulate(seen.begin(), seen.end(), 0.0);
          expected_avg.push_back(static_cast<float>(sum / double(p.include_pad ? padded_taps : seen.size())));
        }
    for (const char* op : {"MaxPool", "AveragePool"}) {
      OpTest t(op);
      t.input(Tensor::f32({1, channels, p.h, p.w}, x))
          .attr("kernel_shape", Ints{p.kh, p.kw})
          .attr("strides", Ints{p.sh, p.sw})
          .attr("pads", Ints{p.pt, p.pl, p.pb, p.pr})
          .attr("ceil_mode", p.ceil);
      if (std::string(op) == "AveragePool") t.attr("count_include_pad", p.include_pad);
      const bool max = std::string(op) == "MaxPool";
      auto out = t.run(max ? 2 : 1);
      EXPECT_EQ(out[0].shape, (Shape{1, channels, oh, ow})) << op;
      EXPECT_TRUE(all_close(out[0].values<float>(), max ? expected_max : expected_avg)) << op;
      if (max) {
        EXPECT_EQ(out[1].values<int64_t>(), expected_index);
      }
    }
  }
}

TEST(GlobalPool, AverageAndMaxPerChannel) {
  const std::vector<float> x = {1, 2, 3, 4, -1, -2, -3, -5, 10, 0, 0, 0};
  auto avg = OpTest("GlobalAveragePool").input(Tensor::f32({1, 3, 2, 2}, x)).run();
  EXPECT_EQ(avg[0].shape, (Shape{1, 3, 1, 1}));
  EXPECT_EQ(avg[0].values<float>(), (std::vector<float>{2.5f, -2.75f, 2.5f}));
  auto max = OpTest("GlobalMaxPool").input(Tensor::f32({1, 3, 2, 2}, x)).run();
  EXPECT_EQ(max[0].values<float>(), (std::vector<float>{4, -1, 10}));
}

TEST(GlobalPool, AnySpatialRank) {
  auto one_d = OpTest("GlobalAveragePool").input(Tensor::f32({2, 1, 3}, {1, 2, 6, 0, 0, 3})).run();
  EXPECT_EQ(one_d[0].shape, (Shape{2, 1, 1}));
  EXPECT_EQ(one_d[0].values<float>(), (std::vector<float>{3, 1}));
  auto four_d = OpTest("GlobalMaxPool").input(Tensor::f32({1, 1, 2, 2, 2, 2}, iota(16, -8))).run();
  EXPECT_EQ(four_d[0].shape, (Shape{1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(four_d[0].values<float>(), (std::vector<float>{7}));
}

TEST(Pool, Rejections) {
  auto x = [] { return Tensor::f32({1, 1, 4, 4}, std::vector<float>(16)); };
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{2, 2}).build(3), Error);  // Y, Indices only
  EXPECT_THROW(OpTest("AveragePool").input(x()).attr("kernel_shape", Ints{2, 2}).build(2), Error);
  EXPECT_THROW(OpTest("MaxPool").input(x()).build(), Error);                                    // no kernel_shape
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{2}).build(), Error);
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{5, 2}).build(), Error);  // window too big
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{2, 2}).attr("ceil_mode", int64_t{2}).build(),
               Error);
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{2, 2}).attr("storage_order", int64_t{2}).build(),
               Error);
  EXPECT_THROW(OpTest("MaxPool").input(x()).attr("kernel_shape", Ints{0, 2}).build(), Error);
  EXPECT_THROW(OpTest("AveragePool").input(x()).attr("kernel_shape", Ints{2, 2}).attr("dilations", Ints{1, 1}).build(),
               Error);
  EXPECT_THROW(
      OpTest("AveragePool").input(x()).attr("kernel_shape", Ints{2, 2}).attr("count_include_pad", int64_t{3}).build(),
      Error);
  EXPECT_THROW(
      OpTest("AveragePool").input(Tensor::f32({4, 4}, std::vector<float>(16))).attr("kernel_shape", Ints{2}).build(),
      Error);
  EXPECT_THROW(OpTest("AveragePool").input(Tensor::i64({1, 1, 2}, {1, 2})).attr("kernel_shape", Ints{2}).build(),
               Error);
  EXPECT_THROW(OpTest("GlobalAveragePool").input(Tensor::f32({4}, std::vector<float>(4))).build(), Error);
  EXPECT_THROW(OpTest("GlobalMaxPool").input(Tensor::i64({1, 1, 2}, {1, 2})).build(), Error);
  EXPECT_THROW(OpTest("AveragePool").input(Tensor::u8({1, 1, 2}, {1, 2})).attr("kernel_shape", Ints{2}).build(), Error);
  EXPECT_THROW(OpTest("MaxPool").input(Tensor{DType::kFloat16, {1, 1, 1}, {0, 0x3c}}).attr("kernel_shape", Ints{1}).build(),
               Error);
  EXPECT_THROW(OpTest("MaxPool").input(Tensor::boolean({1, 1, 2}, {true, false})).attr("kernel_shape", Ints{2}).build(),
               Error);
}

}  // namespace
}  // namespace omni::testing
