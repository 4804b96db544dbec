#include <gtest/gtest.h>

#include <limits>
#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin = std::numeric_limits<int64_t>::min();

std::vector<int64_t> iota64(size_t n, int64_t first = 0) {
  std::vector<int64_t> v(n);
  std::iota(v.begin(), v.end(), first);
  return v;
}

Tensor ints(const std::vector<int64_t>& v) { return Tensor::i64({static_cast<int64_t>(v.size())}, v); }

// Slice of `x` with constant starts/ends and optional axes/steps (empty: omitted).
OpTest slice(Tensor x, std::vector<int64_t> starts, std::vector<int64_t> ends, std::vector<int64_t> axes = {},
             std::vector<int64_t> steps = {}) {
  OpTest t("Slice");
  t.input(std::move(x)).constant(ints(starts)).constant(ints(ends));
  if (!axes.empty()) {
    t.constant(ints(axes));
  } else if (!steps.empty()) {
    t.no_input();
  }
  if (!steps.empty()) t.constant(ints(steps));
  return t;
}

TEST(Slice, OnnxExampleWithSteps) {
  auto out = slice(Tensor::f32({2, 4}, {1, 2, 3, 4, 5, 6, 7, 8}), {1, 0}, {2, 3}, {0, 1}, {1, 2}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{5, 7}));
}

TEST(Slice, OnnxExampleNegativeStartClampedEnd) {
  auto out = slice(Tensor::f32({2, 4}, {1, 2, 3, 4, 5, 6, 7, 8}), {0, 1}, {-1, 1000}).run();
  EXPECT_EQ(out[0].shape, (Shape{1, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{2, 3, 4}));
}

TEST(Slice, PyTorchToTheEndAndFlip) {
  // x[2:] exports as ends = INT64_MAX; x.flip(0) as starts -1, ends INT64_MIN, steps -1.
  auto tail = slice(Tensor::i64({10}, iota64(10)), {2}, {kMax}).run();
  EXPECT_EQ(tail[0].values<int64_t>(), iota64(8, 2));
  auto flipped = slice(Tensor::i64({5}, {1, 2, 3, 4, 5}), {-1}, {kMin}, {0}, {-1}).run();
  EXPECT_EQ(flipped[0].values<int64_t>(), (std::vector<int64_t>{5, 4, 3, 2, 1}));
  auto huge_steps = slice(Tensor::i64({5}, {1, 2, 3, 4, 5}), {1}, {kMax}, {0}, {kMax}).run();
  EXPECT_EQ(huge_steps[0].values<int64_t>(), (std::vector<int64_t>{2}));
  auto huge_negative = slice(Tensor::i64({5}, {1, 2, 3, 4, 5}), {kMax}, {kMin}, {0}, {kMin}).run();
  EXPECT_EQ(huge_negative[0].values<int64_t>(), (std::vector<int64_t>{5}));
}

TEST(Slice, NegativeStepsMatchIndexLoop) {
  // ONNX slice_neg_steps: x[20:0:-1, 10:0:-3, 4:1:-2] of a [20, 10, 5] tensor.
  const std::vector<float> x = random_floats(20 * 10 * 5, 11);
  auto out = slice(Tensor::f32({20, 10, 5}, x), {20, 10, 4}, {0, 0, 1}, {0, 1, 2}, {-1, -3, -2}).run();
  ASSERT_EQ(out[0].shape, (Shape{19, 3, 2}));
  std::vector<float> expected;
  for (int64_t i = 19; i > 0; i -= 1) {
    for (int64_t j = 9; j > 0; j -= 3) {
      for (int64_t k = 4; k > 1; k -= 2) expected.push_back(x[(i * 10 + j) * 5 + k]);
    }
  }
  EXPECT_EQ(out[0].values<float>(), expected);
}

TEST(Slice, NegativeAxesInt32ParamsOddShape) {
  // x[:, 1:6:2, -3:] on [3, 7, 13], axes given as [-1, -2] in int32.
  const std::vector<int64_t> x = iota64(3 * 7 * 13);
  auto out = OpTest("Slice")
                 .input(Tensor::i64({3, 7, 13}, x))
                 .constant(Tensor::i32({2}, {-3, 1}))
                 .constant(Tensor::i32({2}, {1000, 6}))
                 .constant(Tensor::i32({2}, {-1, -2}))
                 .constant(Tensor::i32({2}, {1, 2}))
                 .run();
  ASSERT_EQ(out[0].shape, (Shape{3, 3, 3}));
  std::vector<int64_t> expected;
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t j : {1, 3, 5}) {
      for (int64_t k : {10, 11, 12}) expected.push_back(x[(i * 7 + j) * 13 + k]);
    }
  }
  EXPECT_EQ(out[0].values<int64_t>(), expected);
}

TEST(Slice, ClampedAndEmptyRanges) {
  const Tensor x = Tensor::f32({2, 5}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  // start past the end: empty (ONNX slice_start_out_of_bounds).
  auto past = slice(x, {1000}, {1000}, {1}).run();
  EXPECT_EQ(past[0].shape, (Shape{2, 0}));
  // start before the front clamps to 0.
  auto front = slice(x, {-100}, {2}, {1}).run();
  EXPECT_EQ(front[0].values<float>(), (std::vector<float>{0, 1, 5, 6}));
  // end before start: empty.
  auto backwards = slice(x, {3}, {1}, {1}).run();
  EXPECT_EQ(backwards[0].shape, (Shape{2, 0}));
  // A negative step from beyond the end starts at the last element.
  auto reversed = slice(x, {100, 100}, {-100, 2}, {0, 1}, {-1, -2}).run();
  EXPECT_EQ(reversed[0].shape, (Shape{2, 1}));
  EXPECT_EQ(reversed[0].values<float>(), (std::vector<float>{9, 4}));
  // An empty dim stays empty whatever the step.
  auto empty = slice(Tensor::f32({0, 2}, {}), {-1}, {kMin}, {0}, {-1}).build();
  EXPECT_EQ(empty.value(empty.outputs[0]).shape, (Shape{0, 2}));
}

TEST(Slice, BoolData) {
  auto out = slice(Tensor::boolean({6}, {true, false, false, true, true, false}), {0}, {6}, {0}, {3}).run();
  EXPECT_EQ(out[0].dtype, DType::kBool);
  EXPECT_EQ(out[0].values<uint8_t>(), (std::vector<uint8_t>{1, 1}));
}

TEST(Slice, Rejections) {
  const Tensor x = Tensor::f32({2, 3}, std::vector<float>(6));
  EXPECT_THROW(slice(x, {0}, {1}, {0}, {0}).build(), Error);                                   // step 0
  EXPECT_THROW(slice(x, {0, 0}, {1, 1}, {1, -1}).build(), Error);                              // axis repeated
  EXPECT_THROW(slice(x, {0}, {1}, {2}).build(), Error);                                        // axis out of range
  EXPECT_THROW(slice(x, {0, 0}, {1}).build(), Error);                                          // lengths differ
  EXPECT_THROW(slice(x, {0}, {1}, {0, 1}).build(), Error);                                     // axes longer
  EXPECT_THROW(OpTest("Slice").input(x).input(ints({0})).constant(ints({1})).build(), Error);  // runtime starts
  EXPECT_THROW(OpTest("Slice").input(x).constant(Tensor::f32({1}, {0})).constant(ints({1})).build(), Error);  // float
  EXPECT_THROW(OpTest("Slice").input(x).constant(ints({0})).build(), Error);                                  // arity
}

}  // namespace
}  // namespace omni::testing
