#include <cmath>
#include <functional>
#include <limits>

#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<float> iota_floats(size_t n, float start) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = start + static_cast<float>(i);
  return v;
}

// Expected A op B for A of shape [2, 3, 4] and B broadcast to it; `b_at(i, j, k)` says by
// hand which element of B lines up with A[i][j][k].
std::vector<float> expected_234(const std::vector<float>& a, const std::vector<float>& b,
                                const std::function<size_t(size_t, size_t, size_t)>& b_at,
                                const std::function<float(float, float)>& op) {
  std::vector<float> y;
  for (size_t i = 0; i < 2; ++i)
    for (size_t j = 0; j < 3; ++j)
      for (size_t k = 0; k < 4; ++k) y.push_back(op(a[i * 12 + j * 4 + k], b[b_at(i, j, k)]));
  return y;
}

struct BroadcastCase {
  Shape b_shape;
  std::function<size_t(size_t, size_t, size_t)> b_at;
};

std::vector<BroadcastCase> broadcast_cases() {
  return {
      {{3, 1}, [](size_t, size_t j, size_t) { return j; }},
      {{1}, [](size_t, size_t, size_t) { return size_t{0}; }},
      {{}, [](size_t, size_t, size_t) { return size_t{0}; }},
      {{4}, [](size_t, size_t, size_t k) { return k; }},
      {{2, 1, 4}, [](size_t i, size_t, size_t k) { return i * 4 + k; }},
      {{2, 3, 4}, [](size_t i, size_t j, size_t k) { return i * 12 + j * 4 + k; }},
  };
}

TEST(Arithmetic, BroadcastsAgainst234) {
  const std::vector<std::pair<const char*, std::function<float(float, float)>>> ops = {
      {"Add", std::plus<float>{}}, {"Sub", std::minus<float>{}}, {"Mul", std::multiplies<float>{}},
      {"Div", std::divides<float>{}}};
  const std::vector<float> a = random_floats(24, 1);
  for (const auto& [op, fn] : ops) {
    for (const BroadcastCase& c : broadcast_cases()) {
      SCOPED_TRACE(std::string(op) + " with B " + graph::to_string(c.b_shape));
      const std::vector<float> b = random_floats(static_cast<size_t>(graph::numel(c.b_shape)), 2, 0.5f, 2.0f);
      auto out = OpTest(op).input(Tensor::f32({2, 3, 4}, a)).input(Tensor::f32(c.b_shape, b)).run();
      EXPECT_EQ(out[0].shape, (Shape{2, 3, 4}));
      EXPECT_TRUE(all_close(out[0].values<float>(), expected_234(a, b, c.b_at, fn)));
    }
  }
}

TEST(Arithmetic, SmallerInputFirst) {
  // [3, 1] - [2, 3, 4]: the broadcast side is input 0, order matters for Sub.
  const std::vector<float> a = {10.0f, 20.0f, 30.0f};
  const std::vector<float> b = iota_floats(24, 0.0f);
  auto out = OpTest("Sub").input(Tensor::f32({3, 1}, a)).input(Tensor::f32({2, 3, 4}, b)).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3, 4}));
  std::vector<float> expected;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) expected.push_back(a[j] - b[i * 12 + j * 4 + k]);
  EXPECT_EQ(out[0].values<float>(), expected);
}

TEST(Arithmetic, BothSidesBroadcast) {
  // [3, 1] * [1, 4] -> [3, 4]: an outer product.
  auto out = OpTest("Mul").input(Tensor::f32({3, 1}, {1, 2, 3})).input(Tensor::f32({1, 4}, {1, 10, 100, 1000})).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 4}));
  EXPECT_EQ(out[0].values<float>(),
            (std::vector<float>{1, 10, 100, 1000, 2, 20, 200, 2000, 3, 30, 300, 3000}));
}

TEST(Arithmetic, OddShapes) {
  // [7, 1, 13] + [5, 1] -> [7, 5, 13].
  const std::vector<float> a = random_floats(7 * 13, 5);
  const std::vector<float> b = random_floats(5, 6);
  auto out = OpTest("Add").input(Tensor::f32({7, 1, 13}, a)).input(Tensor::f32({5, 1}, b)).run();
  EXPECT_EQ(out[0].shape, (Shape{7, 5, 13}));
  std::vector<float> expected;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 13; ++k) expected.push_back(a[i * 13 + k] + b[j]);
  EXPECT_EQ(out[0].values<float>(), expected);
}

TEST(Arithmetic, ScalarWithScalarAndEmptyTensor) {
  auto scalar = OpTest("Add").input(Tensor::f32({}, {1.5f})).input(Tensor::f32({}, {2.0f})).run();
  EXPECT_EQ(scalar[0].shape, (Shape{}));
  EXPECT_EQ(scalar[0].values<float>(), (std::vector<float>{3.5f}));
  auto empty = OpTest("Mul").input(Tensor::f32({0, 3}, {})).input(Tensor::f32({3}, {1, 2, 3})).run();
  EXPECT_EQ(empty[0].shape, (Shape{0, 3}));
  EXPECT_TRUE(empty[0].values<float>().empty());
}

TEST(Arithmetic, FloatSpecialValues) {
  auto out = OpTest("Div").input(Tensor::f32({4}, {1, -1, 0, kNaN})).input(Tensor::f32({4}, {0, 0, 0, 1})).run();
  const std::vector<float> y = out[0].values<float>();
  EXPECT_EQ(y[0], kInf);
  EXPECT_EQ(y[1], -kInf);
  EXPECT_TRUE(std::isnan(y[2]));
  EXPECT_TRUE(std::isnan(y[3]));
}

TEST(Arithmetic, Int64) {
  const Tensor a = Tensor::i64({2, 2}, {7, -7, 100, 5});
  const Tensor b = Tensor::i64({2}, {2, -3});
  EXPECT_EQ(OpTest("Add").input(a).input(b).run()[0].values<int64_t>(), (std::vector<int64_t>{9, -10, 102, 2}));
  EXPECT_EQ(OpTest("Sub").input(a).input(b).run()[0].values<int64_t>(), (std::vector<int64_t>{5, -4, 98, 8}));
  EXPECT_EQ(OpTest("Mul").input(a).input(b).run()[0].values<int64_t>(), (std::vector<int64_t>{14, 21, 200, -15}));
  auto div = OpTest("Div").input(a).input(b).run();
  EXPECT_EQ(div[0].dtype, DType::kInt64);
  EXPECT_EQ(div[0].values<int64_t>(), (std::vector<int64_t>{3, 2, 50, -1}));  // truncates toward zero
}

TEST(Arithmetic, Int32DivisionTruncatesTowardZero) {
  auto out = OpTest("Div").input(Tensor::i32({4}, {7, -7, 7, -7})).input(Tensor::i32({4}, {2, 2, -2, -2})).run();
  EXPECT_EQ(out[0].dtype, DType::kInt32);
  EXPECT_EQ(out[0].values<int32_t>(), (std::vector<int32_t>{3, -3, -3, 3}));
}

TEST(Arithmetic, IntegerEdgeCasesAreDefined) {
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  constexpr int32_t kMax = std::numeric_limits<int32_t>::max();
  // Division by zero gives 0; INT_MIN / -1 wraps to INT_MIN.
  auto div = OpTest("Div").input(Tensor::i32({3}, {5, kMin, kMin})).input(Tensor::i32({3}, {0, -1, 1})).run();
  EXPECT_EQ(div[0].values<int32_t>(), (std::vector<int32_t>{0, kMin, kMin}));
  // Overflow wraps (two's complement).
  EXPECT_EQ(OpTest("Add").input(Tensor::i32({1}, {kMax})).input(Tensor::i32({1}, {1})).run()[0].values<int32_t>(),
            (std::vector<int32_t>{kMin}));
  EXPECT_EQ(OpTest("Sub").input(Tensor::i32({1}, {kMin})).input(Tensor::i32({1}, {1})).run()[0].values<int32_t>(),
            (std::vector<int32_t>{kMax}));
  EXPECT_EQ(OpTest("Mul").input(Tensor::i64({1}, {int64_t{1} << 62})).input(Tensor::i64({}, {4})).run()[0].values<int64_t>(),
            (std::vector<int64_t>{0}));
}

// 8-bit integers wrap modulo 2^8 (as numpy); x / 0 is 0 here too.
TEST(Arithmetic, UInt8Wraps) {
  const Tensor a = Tensor::u8({5}, {200, 5, 16, 7, 255});
  const Tensor b = Tensor::u8({5}, {100, 10, 17, 2, 0});
  auto add = OpTest("Add").input(a).input(b).run();
  EXPECT_EQ(add[0].dtype, DType::kUInt8);
  EXPECT_EQ(add[0].values<uint8_t>(), (std::vector<uint8_t>{44, 15, 33, 9, 255}));
  EXPECT_EQ(OpTest("Sub").input(a).input(b).run()[0].values<uint8_t>(), (std::vector<uint8_t>{100, 251, 255, 5, 255}));
  EXPECT_EQ(OpTest("Mul").input(a).input(b).run()[0].values<uint8_t>(), (std::vector<uint8_t>{32, 50, 16, 14, 0}));
  EXPECT_EQ(OpTest("Div").input(a).input(b).run()[0].values<uint8_t>(), (std::vector<uint8_t>{2, 0, 0, 3, 0}));
}

TEST(Arithmetic, Int8WrapsAndTruncates) {
  const Tensor a = Tensor::of<int8_t>({6}, {127, -128, 100, -128, -7, 9});
  const Tensor b = Tensor::of<int8_t>({6}, {1, -1, 3, 0, 2, -2});
  auto add = OpTest("Add").input(a).input(b).run();
  EXPECT_EQ(add[0].dtype, DType::kInt8);
  EXPECT_EQ(add[0].values<int8_t>(), (std::vector<int8_t>{-128, 127, 103, -128, -5, 7}));
  EXPECT_EQ(OpTest("Sub").input(a).input(b).run()[0].values<int8_t>(), (std::vector<int8_t>{126, -127, 97, -128, -9, 11}));
  // 100 * 3 = 300 = 44 + 256; -128 * -1 = 128 wraps to -128.
  EXPECT_EQ(OpTest("Mul").input(a).input(b).run()[0].values<int8_t>(), (std::vector<int8_t>{127, -128, 44, 0, -14, -18}));
  // -128 / -1 wraps to -128; x / 0 = 0; -7 / 2 truncates to -3.
  EXPECT_EQ(OpTest("Div").input(a).input(b).run()[0].values<int8_t>(), (std::vector<int8_t>{127, -128, 33, 0, -3, -4}));
}

TEST(Arithmetic, SmallIntegersBroadcast) {
  // [2, 3] - [3] on uint8: row k of A minus B, wrapping below zero.
  auto out = OpTest("Sub").input(Tensor::u8({2, 3}, {1, 2, 3, 10, 20, 30})).input(Tensor::u8({3}, {2, 2, 2})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{255, 0, 1, 8, 18, 28}));
}

TEST(Arithmetic, Rejections) {
  const Tensor f = Tensor::f32({2, 3, 4}, random_floats(24, 3));
  // Shapes that do not broadcast.
  EXPECT_THROW(OpTest("Add").input(f).input(Tensor::f32({3}, {1, 2, 3})).build(), Error);
  EXPECT_THROW(OpTest("Add").input(f).input(Tensor::f32({2, 1, 3}, {1, 2, 3, 4, 5, 6})).build(), Error);
  EXPECT_THROW(OpTest("Sub").input(Tensor::f32({2}, {1, 2})).input(Tensor::f32({3}, {1, 2, 3})).build(), Error);
  // Mixed or unsupported dtypes.
  EXPECT_THROW(OpTest("Add").input(f).input(Tensor::i64({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Add").input(Tensor::u8({1}, {1})).input(Tensor::of<int8_t>({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Mul").input(Tensor::boolean({1}, {true})).input(Tensor::boolean({1}, {true})).build(), Error);
  const Tensor half{DType::kFloat16, {1}, {0, 0x3c}};
  EXPECT_THROW(OpTest("Div").input(half).input(half).build(), Error);
  // Wrong arity.
  EXPECT_THROW(OpTest("Add").input(f).build(), Error);
  EXPECT_THROW(OpTest("Mul").input(f).input(f).input(f).build(), Error);
}

TEST(Pow, OnnxExample) {
  auto out = OpTest("Pow").input(Tensor::f32({3}, {1, 2, 3})).input(Tensor::f32({3}, {4, 5, 6})).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 32, 729}));
}

TEST(Pow, ConstantScalarExponentBroadcasts) {
  auto out = OpTest("Pow").input(Tensor::f32({2, 3}, {1, 2, 3, -4, 0.5f, 9})).constant(Tensor::f32({}, {2.0f})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 4, 9, 16, 0.25f, 81}));
}

TEST(Pow, IntegerExponents) {
  auto i64 = OpTest("Pow").input(Tensor::f32({2, 3}, {2, 2, 2, -3, -3, 0})).input(Tensor::i64({3}, {3, -1, 0})).run();
  EXPECT_EQ(i64[0].dtype, DType::kFloat32);
  EXPECT_EQ(i64[0].values<float>(), (std::vector<float>{8, 0.5f, 1, -27, -1.0f / 3.0f, 1}));
  auto i32 = OpTest("Pow").input(Tensor::f32({2}, {-1, 10})).constant(Tensor::i32({1}, {5})).run();
  EXPECT_EQ(i32[0].values<float>(), (std::vector<float>{-1, 100000}));
}

TEST(Pow, SpecialValues) {
  auto out = OpTest("Pow").input(Tensor::f32({3}, {-8, 10, 0})).input(Tensor::f32({3}, {1.0f / 3.0f, 100, -1})).run();
  const std::vector<float> y = out[0].values<float>();
  EXPECT_TRUE(std::isnan(y[0]));  // negative base, fractional exponent
  EXPECT_EQ(y[1], kInf);          // overflows float
  EXPECT_EQ(y[2], kInf);
}

TEST(Pow, SmallIntegerExponentsOnFloat) {
  auto i8 = OpTest("Pow").input(Tensor::f32({2}, {2, 3})).input(Tensor::of<int8_t>({2}, {-2, 3})).run();
  EXPECT_EQ(i8[0].values<float>(), (std::vector<float>{0.25f, 27}));
  auto u8 = OpTest("Pow").input(Tensor::f32({2}, {2, 0.5f})).input(Tensor::u8({}, {10})).run();
  EXPECT_EQ(u8[0].values<float>(), (std::vector<float>{1024, 0.0009765625f}));
}

// ONNX backend test_pow_types_int64_int64 / int32_int32, plus zero and broadcast exponents.
TEST(Pow, IntegerBaseIntegerExponent) {
  auto i64 = OpTest("Pow").input(Tensor::i64({3}, {1, 2, 3})).input(Tensor::i64({3}, {4, 5, 6})).run();
  EXPECT_EQ(i64[0].dtype, DType::kInt64);
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{1, 32, 729}));
  auto i32 = OpTest("Pow").input(Tensor::i32({2, 3}, {2, 3, -2, 0, 0, -5})).input(Tensor::i32({3}, {10, 0, 3})).run();
  EXPECT_EQ(i32[0].dtype, DType::kInt32);
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{1024, 1, -8, 0, 1, -125}));
  auto mixed = OpTest("Pow").input(Tensor::i64({2}, {-3, 7})).input(Tensor::of<int8_t>({}, {3})).run();
  EXPECT_EQ(mixed[0].values<int64_t>(), (std::vector<int64_t>{-27, 343}));
}

// Overflow wraps modulo 2^n (numpy's integer power); the expected values multiply step by step.
TEST(Pow, IntegerOverflowWraps) {
  uint64_t three_to_40 = 1;
  for (int i = 0; i < 40; ++i) three_to_40 *= 3;  // modulo 2^64
  auto i64 = OpTest("Pow").input(Tensor::i64({2}, {3, 2})).input(Tensor::i64({2}, {40, 64})).run();
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{static_cast<int64_t>(three_to_40), 0}));
  uint32_t seven_to_20 = 1;
  for (int i = 0; i < 20; ++i) seven_to_20 *= 7;  // modulo 2^32
  auto i32 = OpTest("Pow").input(Tensor::i32({3}, {2, -2, 7})).input(Tensor::i32({3}, {31, 31, 20})).run();
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{std::numeric_limits<int32_t>::min(),
                                                            std::numeric_limits<int32_t>::min(),
                                                            static_cast<int32_t>(seven_to_20)}));
}

// 1 / base^|e| truncated toward zero; 0 to a negative power is 0 (like x / 0).
TEST(Pow, IntegerBaseNegativeExponent) {
  auto out = OpTest("Pow").input(Tensor::i32({6}, {1, -1, -1, 2, 0, -7})).input(Tensor::i32({6}, {-3, -3, -2, -1, -1, -1})).run();
  EXPECT_EQ(out[0].values<int32_t>(), (std::vector<int32_t>{1, -1, 1, 0, 0, 0}));
}

// ONNX backend test_pow_types_int64_float32; fractions truncate toward zero, out-of-range
// results saturate, NaN gives 0 (Cast's rule).
TEST(Pow, IntegerBaseFloatExponent) {
  auto onnx = OpTest("Pow").input(Tensor::i64({3}, {1, 2, 3})).input(Tensor::f32({3}, {4, 5, 6})).run();
  EXPECT_EQ(onnx[0].dtype, DType::kInt64);
  EXPECT_EQ(onnx[0].values<int64_t>(), (std::vector<int64_t>{1, 32, 729}));
  auto i64 = OpTest("Pow").input(Tensor::i64({5}, {2, 10, -8, 10, -10})).input(Tensor::f32({5}, {0.5f, 0.5f, 0.5f, 20, 19})).run();
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{1, 3, 0, std::numeric_limits<int64_t>::max(),
                                                            std::numeric_limits<int64_t>::min()}));
  auto i32 = OpTest("Pow").input(Tensor::i32({4}, {2, -2, 2, 5})).input(Tensor::f32({4}, {31, 31, -1, 1.5f})).run();
  EXPECT_EQ(i32[0].dtype, DType::kInt32);
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{std::numeric_limits<int32_t>::max(),
                                                            std::numeric_limits<int32_t>::min(), 0, 11}));
}

TEST(Pow, Rejections) {
  EXPECT_THROW(OpTest("Pow").input(Tensor::of<int8_t>({1}, {2})).input(Tensor::of<int8_t>({1}, {2})).build(), Error);
  EXPECT_THROW(OpTest("Pow").input(Tensor::u8({1}, {2})).input(Tensor::f32({1}, {2})).build(), Error);
  EXPECT_THROW(OpTest("Pow").input(Tensor::f32({1}, {2})).input(Tensor::boolean({1}, {true})).build(), Error);
  EXPECT_THROW(OpTest("Pow").input(Tensor::i64({1}, {2})).input(Tensor::boolean({1}, {true})).build(), Error);
  EXPECT_THROW(OpTest("Pow").input(Tensor::f32({2}, {2, 3})).input(Tensor::f32({3}, {1, 2, 3})).build(), Error);
}

TEST(Equal, FloatWithNaNAndBroadcast) {
  auto out = OpTest("Equal")
                 .input(Tensor::f32({2, 3}, {1, kNaN, 2, 0.0f, 5, 6}))
                 .input(Tensor::f32({3}, {1, kNaN, 3}))
                 .run();
  EXPECT_EQ(out[0].dtype, DType::kBool);
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0, 0, 0, 0, 0}));
}

TEST(Equal, ZeroSignsAreEqual) {
  auto out = OpTest("Equal").input(Tensor::f32({1}, {0.0f})).input(Tensor::f32({}, {-0.0f})).run();
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1}));
}

TEST(Equal, IntegerAndBool) {
  auto i64 = OpTest("Equal").input(Tensor::i64({4}, {1, 2, 3, 4})).input(Tensor::i64({}, {3})).run();
  EXPECT_EQ(i64[0].values<uint8_t>(), (std::vector<uint8_t>{0, 0, 1, 0}));
  auto i32 = OpTest("Equal").input(Tensor::i32({3, 1}, {1, 2, 3})).input(Tensor::i32({2}, {2, 3})).run();
  EXPECT_EQ(i32[0].shape, (Shape{3, 2}));
  EXPECT_EQ(i32[0].values<uint8_t>(), (std::vector<uint8_t>{0, 0, 1, 0, 0, 1}));
  // A bool byte of 2 (from an untrusted file) is true.
  Tensor odd_true = Tensor::u8({2}, {2, 0});
  odd_true.dtype = DType::kBool;
  auto b = OpTest("Equal").input(odd_true).input(Tensor::boolean({2}, {true, true})).run();
  EXPECT_EQ(b[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0}));
}

TEST(Equal, Rejections) {
  EXPECT_THROW(OpTest("Equal").input(Tensor::f32({1}, {1})).input(Tensor::i64({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Equal").input(Tensor::u8({1}, {1})).input(Tensor::u8({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Equal").input(Tensor::i64({2}, {1, 2})).input(Tensor::i64({3}, {1, 2, 3})).build(), Error);
}

}  // namespace
}  // namespace omni::testing
