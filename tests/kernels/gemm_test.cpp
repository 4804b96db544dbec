// Gemm: hand-computed products with transA / transB, alpha / beta, every C broadcast form,
// a randomized check against a naive loop, and the rejections.
#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

// A = [[1, 2, 3], [4, 5, 6]], B = [[7, 8], [9, 10], [11, 12]]: A B = [[58, 64], [139, 154]].
const std::vector<float> kA = {1, 2, 3, 4, 5, 6};
const std::vector<float> kB = {7, 8, 9, 10, 11, 12};
const std::vector<float> kAT = {1, 4, 2, 5, 3, 6};     // A^T stored [3, 2]
const std::vector<float> kBT = {7, 9, 11, 8, 10, 12};  // B^T stored [2, 3]

TEST(Gemm, PlainNoC) {
  auto out = OpTest("Gemm").input(Tensor::f32({2, 3}, kA)).constant(Tensor::f32({3, 2}, kB)).run();
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{58, 64, 139, 154}));
}

TEST(Gemm, Transposes) {
  const std::vector<float> expected = {58, 64, 139, 154};
  auto ta =
      OpTest("Gemm").input(Tensor::f32({3, 2}, kAT)).input(Tensor::f32({3, 2}, kB)).attr("transA", int64_t{1}).run();
  EXPECT_EQ(ta[0].values<float>(), expected);
  auto tb =
      OpTest("Gemm").input(Tensor::f32({2, 3}, kA)).input(Tensor::f32({2, 3}, kBT)).attr("transB", int64_t{1}).run();
  EXPECT_EQ(tb[0].values<float>(), expected);
  auto both = OpTest("Gemm")
                  .input(Tensor::f32({3, 2}, kAT))
                  .input(Tensor::f32({2, 3}, kBT))
                  .attr("transA", int64_t{1})
                  .attr("transB", int64_t{1})
                  .run();
  EXPECT_EQ(both[0].shape, (Shape{2, 2}));
  EXPECT_EQ(both[0].values<float>(), expected);
}

TEST(Gemm, AlphaBetaAndEveryCBroadcast) {
  struct Case {
    Shape c_shape;
    std::vector<float> c, expected;
  };
  // Y = 2 * AB + 0.5 * C, AB = [[58, 64], [139, 154]].
  const std::vector<Case> cases = {
      {{2, 2}, {2, 4, 6, 8}, {117, 130, 281, 312}},
      {{2}, {2, 4}, {117, 130, 279, 310}},  // per column
      {{1, 2}, {2, 4}, {117, 130, 279, 310}},
      {{2, 1}, {2, 4}, {117, 129, 280, 310}},  // per row
      {{1}, {10}, {121, 133, 283, 313}},
      {{}, {10}, {121, 133, 283, 313}},
      {{1, 1}, {10}, {121, 133, 283, 313}},
  };
  for (const Case& c : cases) {
    auto out = OpTest("Gemm")
                   .input(Tensor::f32({2, 3}, kA))
                   .constant(Tensor::f32({3, 2}, kB))
                   .constant(Tensor::f32(c.c_shape, c.c))
                   .attr("alpha", 2.0f)
                   .attr("beta", 0.5f)
                   .run();
    EXPECT_EQ(out[0].values<float>(), c.expected) << "C " << graph::to_string(c.c_shape);
  }
}

TEST(Gemm, RandomizedAgainstNaive) {
  const int64_t m = 7, k = 13, n = 5;
  for (int trans = 0; trans < 4; ++trans) {
    const bool ta = trans & 1, tb = trans & 2;
    const auto a = random_floats(m * k, 10 + trans), b = random_floats(k * n, 20 + trans), c = random_floats(n, 30);
    std::vector<float> expected;
    for (int64_t i = 0; i < m; ++i)
      for (int64_t j = 0; j < n; ++j) {
        double acc = 0;
        for (int64_t p = 0; p < k; ++p)
          acc += double(ta ? a[p * m + i] : a[i * k + p]) * (tb ? b[j * k + p] : b[p * n + j]);
        expected.push_back(static_cast<float>(-1.5 * acc + 3.0 * c[j]));
      }
    auto out = OpTest("Gemm")
                   .input(Tensor::f32(ta ? Shape{k, m} : Shape{m, k}, a))
                   .input(Tensor::f32(tb ? Shape{n, k} : Shape{k, n}, b))
                   .input(Tensor::f32({n}, c))
                   .attr("transA", int64_t{ta})
                   .attr("transB", int64_t{tb})
                   .attr("alpha", -1.5f)
                   .attr("beta", 3.0f)
                   .run();
    EXPECT_EQ(out[0].shape, (Shape{m, n}));
    EXPECT_TRUE(all_close(out[0].values<float>(), expected, 1e-5f, 1e-5f)) << "transA " << ta << " transB " << tb;
  }
}

TEST(Gemm, Rejections) {
  auto op = [](Shape a, Shape b) {
    OpTest t("Gemm");
    t.input(Tensor::f32(a, std::vector<float>(size_t(graph::numel(a)))))
        .input(Tensor::f32(b, std::vector<float>(size_t(graph::numel(b)))));
    return t;
  };
  EXPECT_THROW(op({2, 3}, {2, 3}).build(), Error);  // K 3 vs 2
  EXPECT_THROW(op({2, 3}, {3, 2}).attr("transA", int64_t{1}).build(), Error);
  EXPECT_THROW(op({2, 3}, {3, 2}).input(Tensor::f32({2, 3}, std::vector<float>(6))).build(), Error);  // C [2, 3]
  EXPECT_THROW(op({2, 3}, {3, 2}).input(Tensor::f32({3}, std::vector<float>(3))).build(), Error);
  EXPECT_THROW(op({2, 3}, {3, 2}).input(Tensor::f32({1, 2, 2}, std::vector<float>(4))).build(), Error);
  EXPECT_THROW(op({1, 2, 3}, {3, 2}).build(), Error);  // A not a matrix
  EXPECT_THROW(op({3}, {3, 2}).build(), Error);
  EXPECT_THROW(OpTest("Gemm").input(Tensor::i64({1, 1}, {1})).input(Tensor::i64({1, 1}, {1})).build(), Error);
}

}  // namespace
}  // namespace omni::testing
