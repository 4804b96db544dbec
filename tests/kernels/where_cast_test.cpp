#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// ---- Where ----

TEST(Where, OnnxExample) {
  auto out = OpTest("Where")
                 .input(Tensor::boolean({2, 2}, {true, false, true, true}))
                 .input(Tensor::f32({2, 2}, {1, 2, 3, 4}))
                 .input(Tensor::f32({2, 2}, {9, 8, 7, 6}))
                 .run();
  EXPECT_EQ(out[0].dtype, DType::kFloat32);
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 8, 3, 4}));
}

TEST(Where, BroadcastsAllThree) {
  // condition [3, 1], X [2, 3, 4], Y [] -> [2, 3, 4]; then condition [1], X [4], Y [3, 1] -> [3, 4].
  const std::vector<bool> c = {true, false, true};
  const std::vector<float> x = random_floats(24, 1);
  auto out = OpTest("Where").input(Tensor::boolean({3, 1}, c)).input(Tensor::f32({2, 3, 4}, x)).input(Tensor::f32({}, {-5})).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3, 4}));
  std::vector<float> expected;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) expected.push_back(c[j] ? x[i * 12 + j * 4 + k] : -5.0f);
  EXPECT_EQ(out[0].values<float>(), expected);

  auto second = OpTest("Where")
                    .input(Tensor::boolean({1}, {false}))
                    .input(Tensor::f32({4}, {1, 2, 3, 4}))
                    .input(Tensor::f32({3, 1}, {7, 8, 9}))
                    .run();
  EXPECT_EQ(second[0].shape, (Shape{3, 4}));
  EXPECT_EQ(second[0].values<float>(), (std::vector<float>{7, 7, 7, 7, 8, 8, 8, 8, 9, 9, 9, 9}));
}

TEST(Where, BroadcastsLeadingUnitDims) {
  // condition [1, 4], X [3, 4], Y [3, 1] -> [3, 4]: size-1 dims ahead of the last one.
  auto out = OpTest("Where")
                 .input(Tensor::boolean({1, 4}, {true, false, false, true}))
                 .input(Tensor::f32({3, 4}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}))
                 .input(Tensor::f32({3, 1}, {-1, -2, -3}))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{3, 4}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, -1, -1, 4, 5, -2, -2, 8, 9, -3, -3, 12}));
}

TEST(Where, IntegerAndBoolValues) {
  auto i64 = OpTest("Where")
                 .input(Tensor::boolean({3}, {true, false, true}))
                 .input(Tensor::i64({3}, {int64_t{1} << 40, 2, 3}))
                 .input(Tensor::i64({}, {-1}))
                 .run();
  EXPECT_EQ(i64[0].dtype, DType::kInt64);
  EXPECT_EQ(i64[0].values<int64_t>(), (std::vector<int64_t>{int64_t{1} << 40, -1, 3}));
  auto i32 = OpTest("Where").input(Tensor::boolean({2}, {false, true})).input(Tensor::i32({2}, {1, 2})).input(Tensor::i32({2}, {3, 4})).run();
  EXPECT_EQ(i32[0].values<int32_t>(), (std::vector<int32_t>{3, 2}));
  auto b = OpTest("Where")
               .input(Tensor::boolean({2}, {false, true}))
               .input(Tensor::boolean({2}, {true, false}))
               .input(Tensor::boolean({}, {true}))
               .run();
  EXPECT_EQ(b[0].dtype, DType::kBool);
  EXPECT_EQ(b[0].values<uint8_t>(), (std::vector<uint8_t>{1, 0}));
}

TEST(Where, AnyNonzeroConditionByteIsTrue) {
  Tensor condition = Tensor::u8({3}, {0, 2, 255});
  condition.dtype = DType::kBool;
  auto out = OpTest("Where").input(condition).input(Tensor::f32({}, {1})).input(Tensor::f32({}, {0})).run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0, 1, 1}));
}

TEST(Where, Rejections) {
  const Tensor c = Tensor::boolean({2}, {true, false});
  const Tensor x = Tensor::f32({2}, {1, 2});
  EXPECT_THROW(OpTest("Where").input(Tensor::f32({2}, {1, 0})).input(x).input(x).build(), Error);  // float condition
  EXPECT_THROW(OpTest("Where").input(c).input(x).input(Tensor::i64({2}, {1, 2})).build(), Error);  // X/Y dtypes differ
  EXPECT_THROW(OpTest("Where").input(c).input(x).input(Tensor::f32({3}, {1, 2, 3})).build(), Error);
  EXPECT_THROW(OpTest("Where").input(Tensor::boolean({3}, {1, 0, 1})).input(x).input(x).build(), Error);
  EXPECT_THROW(OpTest("Where").input(c).input(x).build(), Error);  // arity
}

// ---- Cast ----

// ONNX TensorProto data type codes.
constexpr int64_t kFloat = 1, kUInt8 = 2, kInt8 = 3, kInt32 = 6, kInt64 = 7, kBool = 9, kFloat16 = 10, kBFloat16 = 16;

Tensor cast(const Tensor& x, int64_t to) { return OpTest("Cast").input(x).attr("to", to).run()[0]; }

TEST(Cast, FloatToInt64TruncatesAndSaturates) {
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min(), kMax = std::numeric_limits<int64_t>::max();
  const Tensor y = cast(Tensor::f32({10}, {1.9f, -1.9f, 0.5f, -0.5f, 1e20f, -1e20f, kNaN, kInf, -kInf, 9.2233720e18f}), kInt64);
  EXPECT_EQ(y.dtype, DType::kInt64);
  EXPECT_EQ(y.values<int64_t>(), (std::vector<int64_t>{1, -1, 0, 0, kMax, kMin, 0, kMax, kMin, kMax}));
  // The largest float below 2^63 converts exactly.
  EXPECT_EQ(cast(Tensor::f32({1}, {9.2233715e18f}), kInt64).values<int64_t>(), (std::vector<int64_t>{9223371487098961920}));
}

TEST(Cast, FloatToInt32) {
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min(), kMax = std::numeric_limits<int32_t>::max();
  const Tensor y = cast(Tensor::f32({6}, {2147483648.0f, 2147483520.0f, -2147483648.0f, -3e9f, kNaN, -7.99f}), kInt32);
  EXPECT_EQ(y.values<int32_t>(), (std::vector<int32_t>{kMax, 2147483520, kMin, kMin, 0, -7}));
}

TEST(Cast, FloatToSmallIntegers) {
  EXPECT_EQ(cast(Tensor::f32({6}, {-1, -0.5f, 3.7f, 255.9f, 256, kNaN}), kUInt8).values<uint8_t>(),
            (std::vector<uint8_t>{0, 0, 3, 255, 255, 0}));
  EXPECT_EQ(cast(Tensor::f32({5}, {-128.5f, -200, 127.9f, 200, -3.5f}), kInt8).values<int8_t>(),
            (std::vector<int8_t>{-128, -128, 127, 127, -3}));
}

TEST(Cast, ToBoolIsNonzero) {
  const Tensor y = cast(Tensor::f32({5}, {0.0f, -0.0f, 0.1f, kNaN, -kInf}), kBool);
  EXPECT_EQ(y.dtype, DType::kBool);
  EXPECT_EQ(y.values<uint8_t>(), (std::vector<uint8_t>{0, 0, 1, 1, 1}));
  EXPECT_EQ(cast(Tensor::i64({3}, {0, -5, int64_t{1} << 40}), kBool).values<uint8_t>(), (std::vector<uint8_t>{0, 1, 1}));
}

TEST(Cast, FromBool) {
  Tensor b = Tensor::u8({3}, {1, 0, 7});  // a byte of 7 is true too
  b.dtype = DType::kBool;
  EXPECT_EQ(cast(b, kFloat).values<float>(), (std::vector<float>{1, 0, 1}));
  EXPECT_EQ(cast(b, kInt64).values<int64_t>(), (std::vector<int64_t>{1, 0, 1}));
  EXPECT_EQ(cast(b, kBool).values<uint8_t>(), (std::vector<uint8_t>{1, 0, 1}));
}

TEST(Cast, IntegerNarrowingWraps) {
  EXPECT_EQ(cast(Tensor::i64({3}, {(int64_t{1} << 32) + 5, -1, int64_t{1} << 31}), kInt32).values<int32_t>(),
            (std::vector<int32_t>{5, -1, std::numeric_limits<int32_t>::min()}));
  EXPECT_EQ(cast(Tensor::i32({3}, {300, -1, 255}), kUInt8).values<uint8_t>(), (std::vector<uint8_t>{44, 255, 255}));
  EXPECT_EQ(cast(Tensor::u8({2}, {200, 5}), kInt8).values<int8_t>(), (std::vector<int8_t>{-56, 5}));
  EXPECT_EQ(cast(Tensor::of<int8_t>({2}, {-5, 127}), kInt64).values<int64_t>(), (std::vector<int64_t>{-5, 127}));
  EXPECT_EQ(cast(Tensor::of<int8_t>({1}, {-1}), kUInt8).values<uint8_t>(), (std::vector<uint8_t>{255}));
}

TEST(Cast, IntegerToFloatRoundsToNearest) {
  EXPECT_EQ(cast(Tensor::i64({3}, {(int64_t{1} << 24) + 1, -3, int64_t{1} << 62}), kFloat).values<float>(),
            (std::vector<float>{16777216.0f, -3.0f, 4.611686e18f}));
}

// A tensor of `dtype` holding `values` (small non-negative integers every dtype holds; bool
// stores v != 0), written byte by byte independently of the kernel.
Tensor holding(DType dtype, const std::vector<int>& values) {
  Tensor t{dtype, {static_cast<int64_t>(values.size())}, std::vector<uint8_t>(values.size() * dtype_size(dtype))};
  for (size_t i = 0; i < values.size(); ++i) {
    uint8_t* at = t.bytes.data() + i * dtype_size(dtype);
    const int v = values[i];
    if (dtype == DType::kFloat32) {
      const float f = static_cast<float>(v);
      std::memcpy(at, &f, sizeof f);
    } else if (dtype == DType::kInt64) {
      const int64_t x = v;
      std::memcpy(at, &x, sizeof x);
    } else if (dtype == DType::kInt32) {
      const int32_t x = v;
      std::memcpy(at, &x, sizeof x);
    } else if (dtype == DType::kFloat16 || dtype == DType::kBFloat16) {
      // The bit patterns, worked out by hand: sign, exponent, mantissa.
      static const std::map<int, uint16_t> kHalf = {{0, 0x0000}, {1, 0x3c00}, {2, 0x4000}, {5, 0x4500}, {100, 0x5640}};
      static const std::map<int, uint16_t> kBrain = {{0, 0x0000}, {1, 0x3f80}, {2, 0x4000}, {5, 0x40a0}, {100, 0x42c8}};
      const uint16_t bits = (dtype == DType::kFloat16 ? kHalf : kBrain).at(v);
      std::memcpy(at, &bits, sizeof bits);
    } else {
      *at = static_cast<uint8_t>(dtype == DType::kBool ? (v != 0) : v);
    }
  }
  return t;
}

// Every pair of the eight dtypes: checks that dispatch is complete and each path converts.
TEST(Cast, EveryPairOfTypes) {
  const std::vector<int> values = {0, 1, 2, 5, 100};
  const std::vector<int> as_bool = {0, 1, 1, 1, 1};
  const std::vector<std::pair<DType, int64_t>> types = {{DType::kFloat32, kFloat}, {DType::kUInt8, kUInt8},
                                                        {DType::kInt8, kInt8},     {DType::kInt32, kInt32},
                                                        {DType::kInt64, kInt64},   {DType::kBool, kBool},
                                                        {DType::kFloat16, kFloat16}, {DType::kBFloat16, kBFloat16}};
  for (const auto& [from, from_code] : types) {
    for (const auto& [to, to_code] : types) {
      SCOPED_TRACE(std::string(dtype_name(from)) + " -> " + std::string(dtype_name(to)));
      const Tensor y = cast(holding(from, values), to_code);
      EXPECT_EQ(y.dtype, to);
      EXPECT_EQ(y.shape, (Shape{5}));
      EXPECT_EQ(y.bytes, holding(to, from == DType::kBool ? as_bool : values).bytes);
    }
  }
}

// ---- Cast to and from float16 / bfloat16 (bit patterns worked out by hand) ----

Tensor bits16(DType dtype, const std::vector<uint16_t>& bits) {
  Tensor t{dtype, {static_cast<int64_t>(bits.size())}, std::vector<uint8_t>(bits.size() * 2)};
  std::memcpy(t.bytes.data(), bits.data(), t.bytes.size());
  return t;
}
Tensor f32_bits(const std::vector<uint32_t>& bits) {
  std::vector<float> v;
  for (uint32_t b : bits) v.push_back(std::bit_cast<float>(b));
  return Tensor::f32({static_cast<int64_t>(v.size())}, v);
}
std::vector<uint32_t> bits_of(const std::vector<float>& v) {
  std::vector<uint32_t> bits;
  for (float f : v) bits.push_back(std::bit_cast<uint32_t>(f));
  return bits;
}

TEST(Cast, FloatToFloat16RoundsToNearestEven) {
  const Tensor y = cast(Tensor::f32({10}, {1.0f, -2.0f, 0.1f, 65504.0f, 65519.0f, 65520.0f, 1e6f,
                                          1.0f + 0x1p-11f,              // halfway 0x3c00 / 0x3c01: even
                                          1.0f + 3 * 0x1p-11f,          // halfway 0x3c01 / 0x3c02: even
                                          1.0f + 0x1p-11f + 0x1p-20f}),  // just above halfway: up
                        kFloat16);
  EXPECT_EQ(y.dtype, DType::kFloat16);
  EXPECT_EQ(y.values<uint16_t>(),
            (std::vector<uint16_t>{0x3c00, 0xc000, 0x2e66, 0x7bff, 0x7bff, 0x7c00, 0x7c00, 0x3c00, 0x3c02, 0x3c01}));
}

TEST(Cast, FloatToFloat16SpecialAndSubnormal) {
  const Tensor y = cast(Tensor::f32({11}, {kInf, -kInf, -0.0f, 0x1p-24f, 0x1p-25f, 1.5f * 0x1p-25f, 3 * 0x1p-25f,
                                          0x1p-14f, 0x1p-14f - 0x1p-25f,  // halfway 0x03ff / 0x0400: even
                                          1e-30f, -std::numeric_limits<float>::denorm_min()}),
                        kFloat16);
  EXPECT_EQ(y.values<uint16_t>(),
            (std::vector<uint16_t>{0x7c00, 0xfc00, 0x8000, 0x0001, 0x0000, 0x0001, 0x0002, 0x0400, 0x0400, 0x0000, 0x8000}));
  // NaN stays NaN, sign kept: exponent all ones, mantissa nonzero.
  const std::vector<uint16_t> nan = cast(Tensor::f32({2}, {kNaN, -kNaN}), kFloat16).values<uint16_t>();
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(nan[i] & 0x7c00, 0x7c00);
    EXPECT_NE(nan[i] & 0x03ff, 0);
    EXPECT_EQ((nan[i] & 0x8000) != 0, i == 1);
  }
}

TEST(Cast, Float16ToFloatIsExact) {
  const Tensor y = cast(bits16(DType::kFloat16, {0x3c00, 0x7bff, 0x0001, 0x03ff, 0x8000, 0x7c00, 0xfc00, 0x3555, 0xbe00}),
                        kFloat);
  EXPECT_EQ(y.dtype, DType::kFloat32);
  EXPECT_EQ(bits_of(y.values<float>()),
            bits_of({1.0f, 65504.0f, 0x1p-24f, 1023 * 0x1p-24f, -0.0f, kInf, -kInf, 0.333251953125f, -1.5f}));
  const std::vector<float> nan = cast(bits16(DType::kFloat16, {0x7e00, 0xfc01}), kFloat).values<float>();
  EXPECT_TRUE(std::isnan(nan[0]));
  EXPECT_TRUE(std::isnan(nan[1]) && std::signbit(nan[1]));
}

// Every float16 value, decoded here from its fields with ldexp.
double decode_half(uint16_t h) {
  const int exponent = (h >> 10) & 0x1f, mantissa = h & 0x3ff;
  const double magnitude = exponent == 0 ? std::ldexp(mantissa, -24) : std::ldexp(1024 + mantissa, exponent - 25);
  return (h & 0x8000) ? -magnitude : magnitude;
}

TEST(Cast, EveryFloat16ValueToFloatAndBack) {
  std::vector<uint16_t> all;
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if (((h >> 10) & 0x1f) != 0x1f) all.push_back(static_cast<uint16_t>(h));  // finite ones
  }
  const std::vector<float> as_float = cast(bits16(DType::kFloat16, all), kFloat).values<float>();
  for (size_t i = 0; i < all.size(); ++i) ASSERT_EQ(static_cast<double>(as_float[i]), decode_half(all[i])) << all[i];
  EXPECT_EQ(cast(Tensor::f32({static_cast<int64_t>(all.size())}, as_float), kFloat16).values<uint16_t>(), all);
}

// Halfway between two neighbouring positive float16 values (exact in float), the one with
// the even mantissa wins; a hair either side, the nearer one.
TEST(Cast, EveryFloat16MidpointRoundsToEven) {
  std::vector<float> mid, below, above;
  for (uint16_t h = 0; h < 0x7bff; ++h) {
    const double m = (decode_half(h) + decode_half(static_cast<uint16_t>(h + 1))) / 2;
    mid.push_back(static_cast<float>(m));
    below.push_back(std::nextafter(static_cast<float>(m), 0.0f));
    above.push_back(std::nextafter(static_cast<float>(m), kInf));
  }
  const auto n = static_cast<int64_t>(mid.size());
  const std::vector<uint16_t> y_mid = cast(Tensor::f32({n}, mid), kFloat16).values<uint16_t>();
  const std::vector<uint16_t> y_below = cast(Tensor::f32({n}, below), kFloat16).values<uint16_t>();
  const std::vector<uint16_t> y_above = cast(Tensor::f32({n}, above), kFloat16).values<uint16_t>();
  for (uint16_t h = 0; h < 0x7bff; ++h) {
    ASSERT_EQ(y_mid[h], (h % 2 == 0) ? h : h + 1) << h;
    ASSERT_EQ(y_below[h], h) << h;
    ASSERT_EQ(y_above[h], h + 1) << h;
  }
}

TEST(Cast, FloatToBFloat16RoundsToNearestEven) {
  const Tensor y = cast(f32_bits({0x3f800000, 0x3f808000, 0x3f818000, 0x3f808001, 0xc0400000, 0x7f7fffff, 0x7f800000,
                                  0x80000000, 0x00010000}),
                        kBFloat16);
  EXPECT_EQ(y.dtype, DType::kBFloat16);
  EXPECT_EQ(y.values<uint16_t>(),
            (std::vector<uint16_t>{0x3f80, 0x3f80, 0x3f82, 0x3f81, 0xc040, 0x7f80, 0x7f80, 0x8000, 0x0001}));
  // NaN, even one whose payload lies only in the low 16 bits, stays NaN (quiet), sign kept.
  EXPECT_EQ(cast(f32_bits({0x7f800001, 0xffc00000}), kBFloat16).values<uint16_t>(), (std::vector<uint16_t>{0x7fc0, 0xffc0}));
}

// Every bfloat16 value h (finite, both signs) as the top half of a float whose low half is
// just under, at and just over the midpoint to h + 1: down, to even, up.
TEST(Cast, EveryBFloat16MidpointRoundsToEven) {
  std::vector<uint32_t> inputs;
  std::vector<uint16_t> expected;
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7f80u) == 0x7f80u) continue;  // Inf and NaN
    for (uint32_t low : {0x7fffu, 0x8000u, 0x8001u}) {
      inputs.push_back(h << 16 | low);
      expected.push_back(static_cast<uint16_t>(low < 0x8000u || (low == 0x8000u && h % 2 == 0) ? h : h + 1));
    }
  }
  EXPECT_EQ(cast(f32_bits(inputs), kBFloat16).values<uint16_t>(), expected);
}

TEST(Cast, BFloat16ToFloatIsExact) {
  const Tensor y = cast(bits16(DType::kBFloat16, {0x3f80, 0xc040, 0x7f80, 0x8000, 0x0001, 0x3eab}), kFloat);
  EXPECT_EQ(bits_of(y.values<float>()),
            (std::vector<uint32_t>{0x3f800000, 0xc0400000, 0x7f800000, 0x80000000, 0x00010000, 0x3eab0000}));
  EXPECT_TRUE(std::isnan(cast(bits16(DType::kBFloat16, {0x7fc1}), kFloat).values<float>()[0]));
}

TEST(Cast, IntegersToFloat16) {
  // 2049 and 2051 lie halfway between float16 neighbours (spacing 2 above 2048): ties to even.
  EXPECT_EQ(cast(Tensor::i32({5}, {2049, 2051, 70000, -65504, -3}), kFloat16).values<uint16_t>(),
            (std::vector<uint16_t>{0x6800, 0x6802, 0x7c00, 0xfbff, 0xc200}));
  EXPECT_EQ(cast(Tensor::i64({2}, {int64_t{1} << 40, 100}), kFloat16).values<uint16_t>(),
            (std::vector<uint16_t>{0x7c00, 0x5640}));
  EXPECT_EQ(cast(Tensor::of<int8_t>({2}, {-128, 127}), kBFloat16).values<uint16_t>(), (std::vector<uint16_t>{0xc300, 0x42fe}));
}

TEST(Cast, Float16ToIntegersAndBool) {
  const Tensor h = bits16(DType::kFloat16, {0x5640, 0xfc00, 0x7e00, 0xbe00, 0x7bff});  // 100, -inf, NaN, -1.5, 65504
  EXPECT_EQ(cast(h, kInt32).values<int32_t>(),
            (std::vector<int32_t>{100, std::numeric_limits<int32_t>::min(), 0, -1, 65504}));
  EXPECT_EQ(cast(h, kInt8).values<int8_t>(), (std::vector<int8_t>{100, -128, 0, -1, 127}));
  EXPECT_EQ(cast(bits16(DType::kFloat16, {0x8000, 0x0001, 0x7e00}), kBool).values<uint8_t>(),
            (std::vector<uint8_t>{0, 1, 1}));
  EXPECT_EQ(cast(bits16(DType::kBFloat16, {0xc2c8, 0x4f80}), kInt64).values<int64_t>(),  // -100, 2^32
            (std::vector<int64_t>{-100, int64_t{1} << 32}));
}

TEST(Cast, BetweenFloat16AndBFloat16) {
  // 0.333251953125 (float16 0x3555) rounds up in bfloat16 to 0.333984375 (0x3eab), which
  // float16 holds exactly (0x3558). bfloat16's largest finite value overflows float16.
  EXPECT_EQ(cast(bits16(DType::kFloat16, {0x3555, 0xfc00}), kBFloat16).values<uint16_t>(),
            (std::vector<uint16_t>{0x3eab, 0xff80}));
  EXPECT_EQ(cast(bits16(DType::kBFloat16, {0x3eab, 0x7f7f}), kFloat16).values<uint16_t>(),
            (std::vector<uint16_t>{0x3558, 0x7c00}));
  // To the same type: bit for bit, a signaling NaN's payload included.
  EXPECT_EQ(cast(bits16(DType::kFloat16, {0x7c01, 0x3555}), kFloat16).values<uint16_t>(),
            (std::vector<uint16_t>{0x7c01, 0x3555}));
}

TEST(Cast, Rejections) {
  const Tensor x = Tensor::f32({2}, {1, 2});
  EXPECT_THROW(OpTest("Cast").input(x).build(), Error);                        // `to` is required
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{11}).build(), Error);  // DOUBLE
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{8}).build(), Error);   // STRING
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{4}).build(), Error);   // UINT16
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{0}).build(), Error);
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", 1.0f).build(), Error);  // wrong attribute type
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{1}).attr("saturate", int64_t{1}).build(), Error);  // opset 19
  EXPECT_THROW(OpTest("Cast").input(bits16(DType::kFloat16, {0, 0})).attr("to", int64_t{11}).build(), Error);
  EXPECT_THROW(OpTest("Cast").input(x).input(x).attr("to", kFloat).build(), Error);
}

}  // namespace
}  // namespace omni::testing
