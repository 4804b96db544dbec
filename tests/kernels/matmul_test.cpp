// MatMul: hand-computed 2-D, 1-D promotion on either side, batched and broadcast batches
// against a naive loop written here (index arithmetic per output element), determinism
// across thread counts, and the rejections.
#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<Tensor> matmul(Shape a_shape, std::vector<float> a, Shape b_shape, std::vector<float> b,
                           SessionOptions options = OpTest::reference_options()) {
  return OpTest("MatMul")
      .input(Tensor::f32(std::move(a_shape), a))
      .input(Tensor::f32(std::move(b_shape), b))
      .run(1, options);
}

TEST(MatMul, TwoByThreeTimesThreeByTwo) {
  auto out = matmul({2, 3}, {1, 2, 3, 4, 5, 6}, {3, 2}, {7, 8, 9, 10, 11, 12});
  EXPECT_EQ(out[0].shape, (Shape{2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{58, 64, 139, 154}));
}

TEST(MatMul, OneDimensionalOperands) {
  auto vec_mat = matmul({3}, {1, 2, 3}, {3, 2}, {7, 8, 9, 10, 11, 12});
  EXPECT_EQ(vec_mat[0].shape, (Shape{2}));
  EXPECT_EQ(vec_mat[0].values<float>(), (std::vector<float>{58, 64}));
  auto mat_vec = matmul({2, 3}, {1, 2, 3, 4, 5, 6}, {3}, {1, 0, -1});
  EXPECT_EQ(mat_vec[0].shape, (Shape{2}));
  EXPECT_EQ(mat_vec[0].values<float>(), (std::vector<float>{-2, -2}));
  auto dot = matmul({3}, {1, 2, 3}, {3}, {4, 5, 6});
  EXPECT_EQ(dot[0].shape, (Shape{}));
  EXPECT_EQ(dot[0].values<float>(), (std::vector<float>{32}));
  auto batched_vec = matmul({2, 2, 3}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, {3}, {1, 1, 1});
  EXPECT_EQ(batched_vec[0].shape, (Shape{2, 2}));
  EXPECT_EQ(batched_vec[0].values<float>(), (std::vector<float>{6, 15, 24, 33}));
  auto vec_batched = matmul({2}, {1, -1}, {3, 2, 2}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  EXPECT_EQ(vec_batched[0].shape, (Shape{3, 2}));
  EXPECT_EQ(vec_batched[0].values<float>(), (std::vector<float>{-2, -2, -2, -2, -2, -2}));
}

// Naive numpy-style matmul: for each output index, map back to A and B by broadcasting.
std::vector<float> naive_matmul(const Shape& as, const std::vector<float>& a, const Shape& bs,
                                const std::vector<float>& b, const Shape& batch) {
  const int64_t m = as[as.size() - 2], k = as.back(), n = bs.back();
  std::vector<float> y;
  const int64_t batches = graph::numel(batch);
  for (int64_t flat = 0; flat < batches; ++flat) {
    // Decompose flat into batch indices, then pick each operand's (broadcast) matrix.
    int64_t a_matrix = 0, b_matrix = 0, a_scale = 1, b_scale = 1, rest = flat;
    for (size_t d = batch.size(); d-- > 0;) {
      const int64_t idx = rest % batch[d];
      rest /= batch[d];
      const size_t off = batch.size() - d;  // position from the right among batch dims
      if (off <= as.size() - 2) {
        const int64_t dim = as[as.size() - 2 - off];
        a_matrix += (dim == 1 ? 0 : idx) * a_scale;
        a_scale *= dim;
      }
      if (off <= bs.size() - 2) {
        const int64_t dim = bs[bs.size() - 2 - off];
        b_matrix += (dim == 1 ? 0 : idx) * b_scale;
        b_scale *= dim;
      }
    }
    for (int64_t i = 0; i < m; ++i)
      for (int64_t j = 0; j < n; ++j) {
        double acc = 0;
        for (int64_t p = 0; p < k; ++p) acc += double(a[(a_matrix * m + i) * k + p]) * b[(b_matrix * k + p) * n + j];
        y.push_back(static_cast<float>(acc));
      }
  }
  return y;
}

TEST(MatMul, BatchedAndBroadcastAgainstNaive) {
  struct Case {
    Shape a, b, y;
  };
  const std::vector<Case> cases = {
      {{2, 3, 4}, {2, 4, 5}, {2, 3, 5}},          {{3, 7, 13}, {13, 1}, {3, 7, 1}},
      {{2, 1, 2, 3}, {3, 3, 2}, {2, 3, 2, 2}},    {{1, 5, 3}, {4, 1, 3, 6}, {4, 1, 5, 6}},
      {{4, 1, 1, 2}, {1, 3, 2, 3}, {4, 3, 1, 3}},
  };
  uint32_t seed = 1;
  for (const Case& c : cases) {
    const auto a = random_floats(size_t(graph::numel(c.a)), seed++),
               b = random_floats(size_t(graph::numel(c.b)), seed++);
    auto out = matmul(c.a, a, c.b, b);
    EXPECT_EQ(out[0].shape, c.y) << graph::to_string(c.a) << " x " << graph::to_string(c.b);
    const Shape batch(c.y.begin(), c.y.end() - 2);
    EXPECT_TRUE(all_close(out[0].values<float>(), naive_matmul(c.a, a, c.b, b, batch), 1e-5f, 1e-5f))
        << graph::to_string(c.a) << " x " << graph::to_string(c.b);
  }
}

TEST(MatMul, BitwiseIdenticalForAnyThreadCount) {
  const auto a = random_floats(3 * 17 * 29, 1), b = random_floats(29 * 11, 2);
  SessionOptions two = OpTest::reference_options();
  two.threads = 2;
  EXPECT_EQ(matmul({3, 17, 29}, a, {29, 11}, b)[0].bytes, matmul({3, 17, 29}, a, {29, 11}, b, two)[0].bytes);
}

TEST(MatMul, Rejections) {
  auto op = [](Shape a, Shape b) {
    OpTest t("MatMul");
    t.input(Tensor::f32(a, std::vector<float>(size_t(graph::numel(a)))))
        .input(Tensor::f32(b, std::vector<float>(size_t(graph::numel(b)))));
    return t;
  };
  EXPECT_THROW(op({2, 3}, {4, 2}).build(), Error);  // inner dims
  EXPECT_THROW(op({3}, {2}).build(), Error);
  EXPECT_THROW(op({2, 2, 3}, {3, 3, 2}).build(), Error);  // batch 2 vs 3
  EXPECT_THROW(op({}, {3}).build(), Error);               // scalar operand
  EXPECT_THROW(OpTest("MatMul").input(Tensor::i64({1, 1}, {1})).input(Tensor::i64({1, 1}, {1})).build(), Error);
  EXPECT_THROW(op({2, 3}, {3, 2}).input(Tensor::f32({2}, {0, 0})).build(), Error);  // arity
}

}  // namespace
}  // namespace omni::testing
