#include <cmath>
#include <cstring>
#include <limits>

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
constexpr int64_t kFloat = 1, kUInt8 = 2, kInt8 = 3, kInt32 = 6, kInt64 = 7, kBool = 9;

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
    } else {
      *at = static_cast<uint8_t>(dtype == DType::kBool ? (v != 0) : v);
    }
  }
  return t;
}

// Every pair of the six dtypes: checks that dispatch is complete and each path converts.
TEST(Cast, EveryPairOfTypes) {
  const std::vector<int> values = {0, 1, 2, 5, 100};
  const std::vector<int> as_bool = {0, 1, 1, 1, 1};
  const std::vector<std::pair<DType, int64_t>> types = {{DType::kFloat32, kFloat}, {DType::kUInt8, kUInt8},
                                                        {DType::kInt8, kInt8},     {DType::kInt32, kInt32},
                                                        {DType::kInt64, kInt64},   {DType::kBool, kBool}};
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

TEST(Cast, Rejections) {
  const Tensor x = Tensor::f32({2}, {1, 2});
  EXPECT_THROW(OpTest("Cast").input(x).build(), Error);                        // `to` is required
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{10}).build(), Error);  // FLOAT16
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{11}).build(), Error);  // DOUBLE
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{8}).build(), Error);   // STRING
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{0}).build(), Error);
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", 1.0f).build(), Error);  // wrong attribute type
  EXPECT_THROW(OpTest("Cast").input(x).attr("to", int64_t{1}).attr("saturate", int64_t{1}).build(), Error);  // opset 19
  const Tensor half{DType::kFloat16, {2}, std::vector<uint8_t>(4)};
  EXPECT_THROW(OpTest("Cast").input(half).attr("to", kFloat).build(), Error);
  EXPECT_THROW(OpTest("Cast").input(x).input(x).attr("to", kFloat).build(), Error);
}

}  // namespace
}  // namespace omni::testing
