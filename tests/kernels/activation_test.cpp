#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::vector<float> run_f32(const std::string& op, const std::vector<float>& x) {
  auto out = OpTest(op).input(Tensor::f32({static_cast<int64_t>(x.size())}, x)).run();
  EXPECT_EQ(out[0].dtype, DType::kFloat32);
  return out[0].values<float>();
}

Tensor scalar(float v) { return Tensor::f32({}, {v}); }

TEST(Relu, ClampsNegativesToZero) {
  auto out = OpTest("Relu").input(Tensor::f32({2, 2}, {-1.5f, 0.0f, 2.0f, -0.0f})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0.0f, 0.0f, 2.0f, 0.0f}));
}

TEST(Relu, RejectsIntegerInput) {
  EXPECT_THROW(OpTest("Relu").input(Tensor::i64({2}, {1, 2})).build(), Error);
}

TEST(LeakyRelu, DefaultAlphaIsOneHundredth) {
  EXPECT_TRUE(all_close(run_f32("LeakyRelu", {-2.0f, -0.5f, 0.0f, 3.0f}), {-0.02f, -0.005f, 0.0f, 3.0f}));
}

TEST(LeakyRelu, OnnxExampleWithAlpha) {
  auto out = OpTest("LeakyRelu").input(Tensor::f32({3}, {-1.0f, 0.0f, 1.0f})).attr("alpha", 0.1f).run();
  EXPECT_TRUE(all_close(out[0].values<float>(), {-0.1f, 0.0f, 1.0f}));
}

TEST(LeakyRelu, RejectsIntegerAlpha) {
  EXPECT_THROW(OpTest("LeakyRelu").input(Tensor::f32({1}, {1.0f})).attr("alpha", int64_t{1}).build(), Error);
}

TEST(Sigmoid, KnownValuesAndSaturation) {
  EXPECT_TRUE(all_close(run_f32("Sigmoid", {0.0f, 1.0f, -1.0f, 100.0f, -100.0f}),
                        {0.5f, 0.7310586f, 0.26894142f, 1.0f, 0.0f}));
}

TEST(Sigmoid, MatchesTanhFormOnOddSize) {
  const std::vector<float> x = random_floats(13, 7, -8.0f, 8.0f);
  std::vector<float> expected;
  for (float v : x) expected.push_back(0.5f * (1.0f + std::tanh(0.5f * v)));
  EXPECT_TRUE(all_close(run_f32("Sigmoid", x), expected, 1e-6f, 1e-5f));
}

TEST(HardSigmoid, DefaultAlphaBeta) {
  EXPECT_TRUE(all_close(run_f32("HardSigmoid", {-3.0f, -1.0f, 0.0f, 1.0f, 3.0f}), {0.0f, 0.3f, 0.5f, 0.7f, 1.0f}));
}

TEST(HardSigmoid, OnnxExampleWithAttributes) {
  auto out = OpTest("HardSigmoid")
                 .input(Tensor::f32({3}, {-1.0f, 0.0f, 1.0f}))
                 .attr("alpha", 0.5f)
                 .attr("beta", 0.6f)
                 .run();
  EXPECT_TRUE(all_close(out[0].values<float>(), {0.1f, 0.6f, 1.0f}));
}

TEST(HardSigmoid, KeepsNaN) { EXPECT_TRUE(std::isnan(run_f32("HardSigmoid", {kNaN})[0])); }

TEST(HardSwish, PiecewiseValues) {
  // x * clamp(x/6 + 1/2, 0, 1)
  EXPECT_TRUE(all_close(run_f32("HardSwish", {-4.0f, -3.0f, -1.0f, 0.0f, 1.0f, 3.0f, 4.0f}),
                        {0.0f, 0.0f, -1.0f / 3.0f, 0.0f, 2.0f / 3.0f, 3.0f, 4.0f}));
}

TEST(Tanh, MatchesExponentialForm) {
  const std::vector<float> x = random_floats(7, 3, -4.0f, 4.0f);
  std::vector<float> expected;
  for (float v : x) {
    const double e = std::exp(2.0 * v);
    expected.push_back(static_cast<float>((e - 1.0) / (e + 1.0)));
  }
  EXPECT_TRUE(all_close(run_f32("Tanh", x), expected, 1e-6f, 1e-5f));
  EXPECT_TRUE(all_close(run_f32("Tanh", {0.0f, 0.5f, -2.0f}), {0.0f, 0.46211716f, -0.9640276f}));
}

TEST(Erf, KnownValues) {
  EXPECT_TRUE(all_close(run_f32("Erf", {0.0f, 0.5f, -1.0f, 3.0f}), {0.0f, 0.5204999f, -0.8427008f, 0.9999779f}));
}

TEST(Exp, KnownValuesAndOverflow) {
  EXPECT_TRUE(all_close(run_f32("Exp", {0.0f, 1.0f, -1.0f, 100.0f, -200.0f}), {1.0f, 2.7182817f, 0.36787945f, kInf, 0.0f}));
}

TEST(Neg, Float) {
  const std::vector<float> y = run_f32("Neg", {1.5f, -2.0f, 0.0f});
  EXPECT_EQ(y, (std::vector<float>{-1.5f, 2.0f, -0.0f}));
  EXPECT_TRUE(std::signbit(y[2]));
}

TEST(Neg, Int64WrapsAtMinimum) {
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
  auto out = OpTest("Neg").input(Tensor::i64({3}, {kMin, -3, 7})).run();
  EXPECT_EQ(out[0].dtype, DType::kInt64);
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{kMin, 3, -7}));
}

TEST(Neg, Int32) {
  auto out = OpTest("Neg").input(Tensor::i32({2, 2}, {1, -2, 0, 2147483647})).run();
  EXPECT_EQ(out[0].dtype, DType::kInt32);
  EXPECT_EQ(out[0].values<int32_t>(), (std::vector<int32_t>{-1, 2, 0, -2147483647}));
}

TEST(Neg, RejectsUInt8AndBool) {
  EXPECT_THROW(OpTest("Neg").input(Tensor::u8({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Neg").input(Tensor::boolean({1}, {true})).build(), Error);
}

TEST(Reciprocal, IncludingZero) {
  EXPECT_EQ(run_f32("Reciprocal", {2.0f, -4.0f, 0.0f, -0.0f}), (std::vector<float>{0.5f, -0.25f, kInf, -kInf}));
}

TEST(Sqrt, NegativeGivesNaN) {
  const std::vector<float> y = run_f32("Sqrt", {4.0f, 2.0f, 0.0f, -1.0f});
  EXPECT_TRUE(all_close({y[0], y[1], y[2]}, {2.0f, 1.4142135f, 0.0f}));
  EXPECT_TRUE(std::isnan(y[3]));
}

TEST(FloatUnaryOps, KeepShapeAndRejectIntegers) {
  for (const char* op : {"LeakyRelu", "Sigmoid", "HardSigmoid", "HardSwish", "Tanh", "Erf", "Exp", "Reciprocal", "Sqrt"}) {
    SCOPED_TRACE(op);
    auto out = OpTest(op).input(Tensor::f32({1, 3, 1}, {0.25f, 0.5f, 1.0f})).run();
    EXPECT_EQ(out[0].shape, (Shape{1, 3, 1}));
    EXPECT_THROW(OpTest(op).input(Tensor::i64({2}, {1, 2})).build(), Error);
    EXPECT_THROW(OpTest(op).input(Tensor::i32({2}, {1, 2})).build(), Error);
  }
}

TEST(FloatUnaryOps, RejectWrongArity) {
  EXPECT_THROW(OpTest("Sigmoid").input(Tensor::f32({1}, {1.0f})).input(Tensor::f32({1}, {1.0f})).build(), Error);
  EXPECT_THROW(OpTest("Tanh").build(), Error);
}

TEST(Clip, NoBoundsIsIdentity) {
  EXPECT_EQ(run_f32("Clip", {-1e30f, -1.0f, 0.0f, 1e30f}), (std::vector<float>{-1e30f, -1.0f, 0.0f, 1e30f}));
}

TEST(Clip, OnnxExampleBothBounds) {
  auto out = OpTest("Clip")
                 .input(Tensor::f32({3}, {-2.0f, 0.0f, 2.0f}))
                 .constant(scalar(-1.0f))
                 .constant(scalar(1.0f))
                 .run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{-1.0f, 0.0f, 1.0f}));
}

TEST(Clip, MinOnly) {
  auto out = OpTest("Clip").input(Tensor::f32({4}, {-6.0f, 0.0f, 6.0f, -kInf})).constant(scalar(0.0f)).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0.0f, 0.0f, 6.0f, 0.0f}));
}

TEST(Clip, MaxOnlyAfterOmittedMin) {
  auto out = OpTest("Clip").input(Tensor::f32({4}, {-6.0f, 0.0f, 6.0f, kInf})).no_input().constant(scalar(0.0f)).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{-6.0f, 0.0f, 0.0f, 0.0f}));
}

TEST(Clip, MinAboveMaxGivesMax) {
  auto out = OpTest("Clip").input(Tensor::f32({3}, {-5.0f, 1.5f, 5.0f})).constant(scalar(2.0f)).constant(scalar(1.0f)).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1.0f, 1.0f, 1.0f}));
}

TEST(Clip, KeepsNaNAndAcceptsShapeOneBounds) {
  auto out = OpTest("Clip")
                 .input(Tensor::f32({2}, {kNaN, 9.0f}))
                 .constant(Tensor::f32({1}, {-1.0f}))
                 .constant(Tensor::f32({1}, {1.0f}))
                 .run();
  const std::vector<float> y = out[0].values<float>();
  EXPECT_TRUE(std::isnan(y[0]));
  EXPECT_EQ(y[1], 1.0f);
}

// ONNX backend test_clip_default_int8_min / _max / _inbounds: int8 X with int8 bounds.
TEST(Clip, Int8DefaultBounds) {
  const Tensor x = Tensor::of<int8_t>({5}, {-128, -3, 0, 4, 127});
  auto min_only = OpTest("Clip").input(x).constant(Tensor::of<int8_t>({}, {0})).run();
  EXPECT_EQ(min_only[0].dtype, DType::kInt8);
  EXPECT_EQ(min_only[0].values<int8_t>(), (std::vector<int8_t>{0, 0, 0, 4, 127}));
  auto max_only = OpTest("Clip").input(x).no_input().constant(Tensor::of<int8_t>({}, {0})).run();
  EXPECT_EQ(max_only[0].values<int8_t>(), (std::vector<int8_t>{-128, -3, 0, 0, 0}));
  EXPECT_EQ(OpTest("Clip").input(x).run()[0].values<int8_t>(), (std::vector<int8_t>{-128, -3, 0, 4, 127}));
}

TEST(Clip, IntegerTypesBothBounds) {
  auto u8 = OpTest("Clip").input(Tensor::u8({4}, {0, 9, 200, 255})).constant(Tensor::u8({1}, {10})).constant(Tensor::u8({}, {200})).run();
  EXPECT_EQ(u8[0].dtype, DType::kUInt8);
  EXPECT_EQ(u8[0].values<uint8_t>(), (std::vector<uint8_t>{10, 10, 200, 200}));
  auto i32 = OpTest("Clip").input(Tensor::i32({2, 2}, {-7, 3, 8, -1})).constant(Tensor::i32({}, {-2})).constant(Tensor::i32({}, {5})).run();
  EXPECT_EQ(i32[0].shape, (Shape{2, 2}));
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{-2, 3, 5, -1}));
  // Bounds beyond what float holds exactly stay exact; min > max gives max.
  constexpr int64_t kBig = (int64_t{1} << 60) + 1;
  auto i64 = OpTest("Clip").input(Tensor::i64({3}, {kBig + 5, -kBig, 0})).no_input().constant(Tensor::i64({}, {kBig})).run();
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{kBig, -kBig, 0}));
  auto crossed = OpTest("Clip").input(Tensor::i64({2}, {-9, 9})).constant(Tensor::i64({}, {3})).constant(Tensor::i64({}, {1})).run();
  EXPECT_EQ(crossed[0].values<int64_t>(), (std::vector<int64_t>{1, 1}));
}

TEST(Clip, RejectsBadBounds) {
  const Tensor x = Tensor::f32({2}, {1.0f, 2.0f});
  // Not a constant: our kernels read the bounds at load.
  EXPECT_THROW(OpTest("Clip").input(x).input(scalar(0.0f)).build(), Error);
  // Not of X's dtype.
  EXPECT_THROW(OpTest("Clip").input(x).constant(Tensor::i64({}, {0})).build(), Error);
  EXPECT_THROW(OpTest("Clip").input(Tensor::i32({1}, {1})).constant(Tensor::i64({}, {0})).build(), Error);
  EXPECT_THROW(OpTest("Clip").input(Tensor::u8({1}, {1})).no_input().constant(Tensor::of<int8_t>({}, {0})).build(), Error);
  // Not a scalar.
  EXPECT_THROW(OpTest("Clip").input(x).constant(Tensor::f32({2}, {0.0f, 1.0f})).build(), Error);
  EXPECT_THROW(OpTest("Clip").input(x).no_input().constant(Tensor::f32({1, 1}, {1.0f})).build(), Error);
  EXPECT_THROW(OpTest("Clip").input(Tensor::i32({1}, {1})).input(Tensor::i32({}, {0})).build(), Error);
  // X of a dtype Clip does not take.
  EXPECT_THROW(OpTest("Clip").input(Tensor::boolean({1}, {true})).build(), Error);
  EXPECT_THROW(OpTest("Clip").input(Tensor{DType::kFloat16, {1}, {0, 0x3c}}).build(), Error);
  // Too many inputs.
  EXPECT_THROW(OpTest("Clip").input(x).constant(scalar(0.0f)).constant(scalar(1.0f)).constant(scalar(1.0f)).build(),
               Error);
}

}  // namespace
}  // namespace omni::testing
