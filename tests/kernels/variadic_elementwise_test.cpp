#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

OpTest three_inputs(const char* op) {
  OpTest t(op);
  t.input(Tensor::f32({3}, {3, 0, 2})).input(Tensor::f32({3}, {1, 3, 4})).input(Tensor::f32({3}, {2, 6, 6}));
  return t;
}

// The ONNX documentation's examples.
TEST(Variadic, OnnxExamples) {
  EXPECT_EQ(three_inputs("Sum").run()[0].values<float>(), (std::vector<float>{6, 9, 12}));
  EXPECT_EQ(three_inputs("Mean").run()[0].values<float>(), (std::vector<float>{2, 3, 4}));
  EXPECT_EQ(three_inputs("Min").run()[0].values<float>(), (std::vector<float>{1, 0, 2}));
  EXPECT_EQ(three_inputs("Max").run()[0].values<float>(), (std::vector<float>{3, 6, 6}));
}

TEST(Variadic, OneInputIsACopy) {
  const std::vector<float> x = random_floats(13, 4);
  for (const char* op : {"Sum", "Mean", "Min", "Max"}) {
    SCOPED_TRACE(op);
    auto out = OpTest(op).input(Tensor::f32({13}, x)).run();
    EXPECT_EQ(out[0].shape, (Shape{13}));
    EXPECT_EQ(out[0].values<float>(), x);
  }
}

// Inputs of shapes [2,3,4], [3,1], [1], [] and [4] together.
struct MixedShapes {
  std::vector<float> a = random_floats(24, 1), b = random_floats(3, 2), c = random_floats(1, 3), d = random_floats(1, 4),
                     e = random_floats(4, 5);
  OpTest op(const char* name) const {
    OpTest t(name);
    t.input(Tensor::f32({2, 3, 4}, a))
        .input(Tensor::f32({3, 1}, b))
        .input(Tensor::f32({1}, c))
        .input(Tensor::f32({}, d))
        .input(Tensor::f32({4}, e));
    return t;
  }
  // f over the five elements that line up at [i][j][k], by hand.
  template <typename F>
  std::vector<float> expected(F f) const {
    std::vector<float> y;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 4; ++k) y.push_back(f({a[i * 12 + j * 4 + k], b[j], c[0], d[0], e[k]}));
    return y;
  }
};

TEST(Variadic, BroadcastsFiveShapes) {
  const MixedShapes m;
  auto sum = m.op("Sum").run();
  EXPECT_EQ(sum[0].shape, (Shape{2, 3, 4}));
  EXPECT_TRUE(all_close(sum[0].values<float>(), m.expected([](std::vector<float> v) {
    double s = 0;
    for (float x : v) s += x;
    return static_cast<float>(s);
  })));
  EXPECT_TRUE(all_close(m.op("Mean").run()[0].values<float>(), m.expected([](std::vector<float> v) {
    double s = 0;
    for (float x : v) s += x;
    return static_cast<float>(s / 5);
  })));
  EXPECT_EQ(m.op("Min").run()[0].values<float>(),
            m.expected([](std::vector<float> v) { return *std::min_element(v.begin(), v.end()); }));
  EXPECT_EQ(m.op("Max").run()[0].values<float>(),
            m.expected([](std::vector<float> v) { return *std::max_element(v.begin(), v.end()); }));
}

TEST(Variadic, OutputLargerThanEveryInput) {
  // [3, 1] and [1, 2] -> [3, 2]; odd sizes.
  auto out = OpTest("Sum").input(Tensor::f32({3, 1}, {1, 2, 3})).input(Tensor::f32({1, 2}, {10, 20})).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{11, 21, 12, 22, 13, 23}));
}

// ONNX's reference is numpy.minimum/maximum, which propagate NaN from either side (so does
// ONNX Runtime since 1.19).
TEST(MinMax, PropagateNaN) {
  for (const char* op : {"Min", "Max"}) {
    SCOPED_TRACE(op);
    auto out = OpTest(op).input(Tensor::f32({4}, {kNaN, 1, 2, kNaN})).input(Tensor::f32({4}, {0, kNaN, 3, kNaN})).run();
    const std::vector<float> y = out[0].values<float>();
    EXPECT_TRUE(std::isnan(y[0]));
    EXPECT_TRUE(std::isnan(y[1]));
    EXPECT_EQ(y[2], std::string(op) == "Min" ? 2.0f : 3.0f);
    EXPECT_TRUE(std::isnan(y[3]));
    // A NaN scalar broadcasts NaN everywhere, whichever input it is.
    auto last = OpTest(op).input(Tensor::f32({3}, {1, 2, 3})).input(Tensor::f32({}, {kNaN})).run();
    for (float v : last[0].values<float>()) EXPECT_TRUE(std::isnan(v));
    auto middle =
        OpTest(op).input(Tensor::f32({3}, {1, 2, 3})).input(Tensor::f32({1}, {kNaN})).input(Tensor::f32({3}, {0, 5, 9})).run();
    for (float v : middle[0].values<float>()) EXPECT_TRUE(std::isnan(v));
  }
}

TEST(Sum, PropagatesNaNAndInf) {
  auto out = OpTest("Sum").input(Tensor::f32({2}, {kNaN, std::numeric_limits<float>::infinity()})).input(Tensor::f32({}, {1})).run();
  const std::vector<float> y = out[0].values<float>();
  EXPECT_TRUE(std::isnan(y[0]));
  EXPECT_EQ(y[1], std::numeric_limits<float>::infinity());
}

TEST(MinMax, Int64) {
  constexpr int64_t kBig = int64_t{1} << 60;
  const Tensor a = Tensor::i64({2, 3}, {5, -kBig, 7, 0, 9, -1});
  const Tensor b = Tensor::i64({3}, {4, 4, kBig});
  auto min = OpTest("Min").input(a).input(b).run();
  EXPECT_EQ(min[0].dtype, DType::kInt64);
  EXPECT_EQ(min[0].values<int64_t>(), (std::vector<int64_t>{4, -kBig, 7, 0, 4, -1}));
  EXPECT_EQ(OpTest("Max").input(a).input(b).run()[0].values<int64_t>(), (std::vector<int64_t>{5, 4, kBig, 4, 9, kBig}));
}

TEST(MinMax, Int32ThreeInputs) {
  auto t = [](const char* op) {
    return OpTest(op)
        .input(Tensor::i32({3}, {3, -8, 2}))
        .input(Tensor::i32({}, {0}))
        .input(Tensor::i32({3}, {1, 9, -4}))
        .run();
  };
  EXPECT_EQ(t("Min")[0].values<int32_t>(), (std::vector<int32_t>{0, -8, -4}));
  EXPECT_EQ(t("Max")[0].values<int32_t>(), (std::vector<int32_t>{3, 9, 2}));
}

TEST(MinMax, SmallIntegers) {
  const Tensor a = Tensor::of<int8_t>({2, 3}, {-128, 127, 0, 5, -5, 1});
  const Tensor b = Tensor::of<int8_t>({3}, {-1, -1, 127});
  auto min = OpTest("Min").input(a).input(b).run();
  EXPECT_EQ(min[0].dtype, DType::kInt8);
  EXPECT_EQ(min[0].values<int8_t>(), (std::vector<int8_t>{-128, -1, 0, -1, -5, 1}));
  EXPECT_EQ(OpTest("Max").input(a).input(b).run()[0].values<int8_t>(), (std::vector<int8_t>{-1, 127, 127, 5, -1, 127}));
  // uint8 compares unsigned: 200 > 100 (as int8, 200 would be -56).
  const Tensor c = Tensor::u8({3}, {200, 0, 255});
  const Tensor d = Tensor::u8({}, {100});
  EXPECT_EQ(OpTest("Min").input(c).input(d).run()[0].values<uint8_t>(), (std::vector<uint8_t>{100, 0, 100}));
  EXPECT_EQ(OpTest("Max").input(c).input(d).input(Tensor::u8({3}, {1, 2, 3})).run()[0].values<uint8_t>(),
            (std::vector<uint8_t>{200, 100, 255}));
}

// 16-bit floats by their bit patterns: 0x3c00 1, 0x4000 2, 0xbe00 -1.5, 0x3800 0.5, 0x0001 the
// smallest subnormal, 0x8000 -0, 0x7bff 65504, 0x7c00 inf, 0x7e00 NaN.
Tensor bits16(DType dtype, Shape shape, const std::vector<uint16_t>& bits) {
  Tensor t{dtype, std::move(shape), std::vector<uint8_t>(bits.size() * 2)};
  std::memcpy(t.bytes.data(), bits.data(), t.bytes.size());
  return t;
}

TEST(MinMax, Float16) {
  const Tensor a = bits16(DType::kFloat16, {5}, {0x3c00, 0xbe00, 0x0001, 0x7c00, 0x7e00});
  const Tensor b = bits16(DType::kFloat16, {5}, {0x4000, 0x3800, 0x8000, 0x7bff, 0x3c00});
  auto min = OpTest("Min").input(a).input(b).run();
  EXPECT_EQ(min[0].dtype, DType::kFloat16);
  const std::vector<uint16_t> y = min[0].values<uint16_t>();
  EXPECT_EQ(std::vector<uint16_t>(y.begin(), y.end() - 1), (std::vector<uint16_t>{0x3c00, 0xbe00, 0x8000, 0x7bff}));
  EXPECT_EQ(y[4] & 0x7c00, 0x7c00);  // NaN propagates
  EXPECT_NE(y[4] & 0x03ff, 0);
  auto max = OpTest("Max").input(a).input(b).input(bits16(DType::kFloat16, {}, {0x3800})).run();
  const std::vector<uint16_t> z = max[0].values<uint16_t>();
  EXPECT_EQ(std::vector<uint16_t>(z.begin(), z.end() - 1), (std::vector<uint16_t>{0x4000, 0x3800, 0x3800, 0x7c00}));
  EXPECT_EQ(z[4] & 0x7c00, 0x7c00);
  EXPECT_NE(z[4] & 0x03ff, 0);
}

TEST(MinMax, BFloat16) {
  // 0x3f80 1, 0x4000 2, 0xc040 -3, 0xff80 -inf.
  const Tensor a = bits16(DType::kBFloat16, {2, 2}, {0x3f80, 0xc040, 0x4000, 0xff80});
  const Tensor b = bits16(DType::kBFloat16, {2}, {0x4000, 0xc040});
  EXPECT_EQ(OpTest("Min").input(a).input(b).run()[0].values<uint16_t>(), (std::vector<uint16_t>{0x3f80, 0xc040, 0x4000, 0xff80}));
  EXPECT_EQ(OpTest("Max").input(a).input(b).run()[0].values<uint16_t>(), (std::vector<uint16_t>{0x4000, 0xc040, 0x4000, 0xc040}));
}

TEST(Variadic, Rejections) {
  const Tensor f = Tensor::f32({2, 3, 4}, random_floats(24, 9));
  for (const char* op : {"Sum", "Mean", "Min", "Max"}) {
    SCOPED_TRACE(op);
    EXPECT_THROW(OpTest(op).build(), Error);  // no inputs
    EXPECT_THROW(OpTest(op).input(f).input(Tensor::f32({3}, {1, 2, 3})).build(), Error);
    EXPECT_THROW(OpTest(op).input(f).input(f).input(Tensor::f32({2, 2, 4}, random_floats(16, 1))).build(), Error);
    EXPECT_THROW(OpTest(op).input(f).input(Tensor::i64({1}, {1})).build(), Error);
    EXPECT_THROW(OpTest(op).input(Tensor::boolean({1}, {true})).build(), Error);
    EXPECT_THROW(OpTest(op).input(f).no_input().build(), Error);  // an omitted input
  }
  // Sum and Mean are float-only in ONNX.
  EXPECT_THROW(OpTest("Sum").input(Tensor::i64({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Mean").input(Tensor::i32({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Sum").input(Tensor::u8({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Mean").input(bits16(DType::kFloat16, {1}, {0x3c00})).build(), Error);
  // Min/Max inputs of different small types.
  EXPECT_THROW(OpTest("Min").input(Tensor::u8({1}, {1})).input(Tensor::of<int8_t>({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Max").input(bits16(DType::kFloat16, {1}, {0})).input(bits16(DType::kBFloat16, {1}, {0})).build(),
               Error);
}

}  // namespace
}  // namespace omni::testing
