// The ops the fusions produce (FusedConv, Gelu, AddRelu, Attention): their schemas and
// reference kernels against independently computed numbers.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "op_test.h"

namespace omni::testing {
namespace {

TEST(Gelu, KnownValues) {
  auto out = OpTest("Gelu").input(Tensor::f32({5}, {0.0f, 1.0f, -1.0f, 2.0f, -3.0f})).run();
  // 0.5 x (1 + erf(x / sqrt 2)), from tables of the normal CDF: x * Phi(x).
  EXPECT_TRUE(all_close(out[0].values<float>(), {0.0f, 0.8413447f, -0.15865526f, 1.9544997f, -0.0040496977f}, 1e-6f, 1e-5f));
}

TEST(Gelu, TanhApproximation) {
  auto out = OpTest("Gelu").input(Tensor::f32({3}, {1.0f, -1.0f, 0.5f})).attr("approximate", std::string("tanh")).run();
  EXPECT_TRUE(all_close(out[0].values<float>(), {0.8411920f, -0.1588080f, 0.3457140f}, 1e-6f, 1e-5f));
}

TEST(Gelu, Rejections) {
  EXPECT_THROW(OpTest("Gelu").input(Tensor::i64({1}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Gelu").input(Tensor::f32({1}, {1.0f})).attr("approximate", std::string("fast")).build(), Error);
}

TEST(AddRelu, BroadcastsAndClamps) {
  auto out = OpTest("AddRelu")
                 .input(Tensor::f32({2, 3}, {1.0f, -2.0f, 3.0f, -4.0f, 5.0f, -6.0f}))
                 .input(Tensor::f32({3}, {0.5f, 1.0f, -4.0f}))
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{2, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1.5f, 0.0f, 0.0f, 0.0f, 6.0f, 0.0f}));
}

TEST(AddRelu, RejectsIntegers) {
  EXPECT_THROW(OpTest("AddRelu").input(Tensor::i64({1}, {1})).input(Tensor::i64({1}, {1})).build(), Error);
}

// A direct 2-D convolution written independently of the kernels: Y[n, m, oy, ox].
std::vector<float> naive_conv2d(const std::vector<float>& x, const Shape& xs, const std::vector<float>& w, const Shape& ws,
                                const std::vector<float>& b, int64_t stride, int64_t pad, Shape& ys) {
  const int64_t n_ = xs[0], c_ = xs[1], h = xs[2], wd = xs[3], m_ = ws[0], kh = ws[2], kw = ws[3];
  const int64_t oh = (h + 2 * pad - kh) / stride + 1, ow = (wd + 2 * pad - kw) / stride + 1;
  ys = {n_, m_, oh, ow};
  std::vector<float> y;
  for (int64_t n = 0; n < n_; ++n)
    for (int64_t m = 0; m < m_; ++m)
      for (int64_t oy = 0; oy < oh; ++oy)
        for (int64_t ox = 0; ox < ow; ++ox) {
          double acc = b.empty() ? 0.0 : b[m];
          for (int64_t c = 0; c < c_; ++c)
            for (int64_t i = 0; i < kh; ++i)
              for (int64_t j = 0; j < kw; ++j) {
                const int64_t iy = oy * stride - pad + i, ix = ox * stride - pad + j;
                if (iy < 0 || iy >= h || ix < 0 || ix >= wd) continue;
                acc += static_cast<double>(x[((n * c_ + c) * h + iy) * wd + ix]) * w[((m * c_ + c) * kh + i) * kw + j];
              }
          y.push_back(static_cast<float>(acc));
        }
  return y;
}

TEST(FusedConv, ResidualThenRelu) {
  const Shape xs = {1, 2, 5, 5}, ws = {3, 2, 3, 3};
  const auto x = random_floats(50, 1), w = random_floats(54, 2), b = random_floats(3, 3);
  Shape ys;
  std::vector<float> expected = naive_conv2d(x, xs, w, ws, b, 2, 1, ys);
  ASSERT_EQ(ys, (Shape{1, 3, 3, 3}));
  const auto r = random_floats(27, 4);
  for (size_t i = 0; i < expected.size(); ++i) expected[i] = std::max(expected[i] + r[i], 0.0f);
  auto out = OpTest("FusedConv")
                 .input(Tensor::f32(xs, x))
                 .constant(Tensor::f32(ws, w))
                 .constant(Tensor::f32({3}, b))
                 .input(Tensor::f32(ys, r))
                 .attr("strides", std::vector<int64_t>{2, 2})
                 .attr("pads", std::vector<int64_t>{1, 1, 1, 1})
                 .attr("activation", std::string("Relu"))
                 .run();
  EXPECT_EQ(out[0].shape, ys);
  EXPECT_TRUE(all_close(out[0].values<float>(), expected, 1e-6f, 1e-5f));
}

TEST(FusedConv, ResidualWithoutBiasOrActivation) {
  const Shape xs = {2, 2, 4, 4}, ws = {2, 2, 1, 1};
  const auto x = random_floats(64, 5), w = random_floats(4, 6), r = random_floats(64, 7);
  Shape ys;
  std::vector<float> expected = naive_conv2d(x, xs, w, ws, {}, 1, 0, ys);
  for (size_t i = 0; i < expected.size(); ++i) expected[i] += r[i];
  auto out = OpTest("FusedConv").input(Tensor::f32(xs, x)).constant(Tensor::f32(ws, w)).no_input().input(Tensor::f32(ys, r)).run();
  EXPECT_TRUE(all_close(out[0].values<float>(), expected, 1e-6f, 1e-5f));
}

TEST(FusedConv, ReluWithoutResidual) {
  const Shape xs = {1, 1, 3, 3}, ws = {1, 1, 2, 2};
  auto out = OpTest("FusedConv")
                 .input(Tensor::f32(xs, {1, 2, 3, 4, 5, 6, 7, 8, 9}))
                 .constant(Tensor::f32(ws, {1, -1, -1, 1}))
                 .constant(Tensor::f32({1}, {0.5f}))
                 .attr("activation", std::string("Relu"))
                 .run();
  // Every 2x2 window gives a - b - d + e = 0, plus the bias.
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0.5f, 0.5f, 0.5f, 0.5f}));
  auto negative = OpTest("FusedConv")
                      .input(Tensor::f32(xs, {1, 2, 3, 4, 5, 6, 7, 8, 9}))
                      .constant(Tensor::f32(ws, {1, 1, 1, 1}))
                      .constant(Tensor::f32({1}, {-14.0f}))
                      .attr("activation", std::string("Relu"))
                      .run();
  EXPECT_EQ(negative[0].values<float>(), (std::vector<float>{0.0f, 2.0f, 10.0f, 14.0f}));
}

TEST(FusedConv, Rejections) {
  auto base = [] {
    return OpTest("FusedConv").input(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f))).constant(Tensor::f32({1, 1, 2, 2}, {1, 1, 1, 1}));
  };
  EXPECT_THROW(base().attr("activation", std::string("Sigmoid")).build(), Error);
  EXPECT_THROW(base().no_input().input(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 0.0f))).build(), Error);  // R not [1,1,2,2]
  EXPECT_THROW(base().attr("group", int64_t{2}).build(), Error);  // Conv's own checks still apply
  EXPECT_NO_THROW(base().build());
}

// Attention computed head by head with explicit matrices, independently of the kernel.
std::vector<float> naive_attention(const std::vector<float>& q, const std::vector<float>& k, const std::vector<float>& v,
                                   const std::vector<float>* mask, int64_t L, int64_t S, int64_t N, int64_t H, int64_t dk,
                                   int64_t dv, float scale) {
  std::vector<float> y(static_cast<size_t>(L * N * H * dv));
  for (int64_t n = 0; n < N; ++n) {
    for (int64_t h = 0; h < H; ++h) {
      // Q_h [L, dk], K_h [S, dk], V_h [S, dv] for this batch and head.
      auto Q = [&](int64_t i, int64_t d) { return q[(i * N + n) * H * dk + h * dk + d]; };
      auto K = [&](int64_t j, int64_t d) { return k[(j * N + n) * H * dk + h * dk + d]; };
      auto V = [&](int64_t j, int64_t e) { return v[(j * N + n) * H * dv + h * dv + e]; };
      for (int64_t i = 0; i < L; ++i) {
        std::vector<double> p(static_cast<size_t>(S));
        for (int64_t j = 0; j < S; ++j) {
          double s = 0;
          for (int64_t d = 0; d < dk; ++d) s += Q(i, d) * K(j, d);
          p[j] = s * scale + (mask ? (*mask)[i * S + j] : 0.0);  // mask [L, S] in these tests
        }
        const double mx = *std::max_element(p.begin(), p.end());
        double total = 0;
        for (double& x : p) total += (x = std::exp(x - mx));
        for (int64_t e = 0; e < dv; ++e) {
          double acc = 0;
          for (int64_t j = 0; j < S; ++j) acc += p[j] / total * V(j, e);
          y[(i * N + n) * H * dv + h * dv + e] = static_cast<float>(acc);
        }
      }
    }
  }
  return y;
}

TEST(Attention, MatchesPerHeadMath) {
  const int64_t L = 3, S = 5, N = 2, H = 2, dk = 4, dv = 3;
  const auto q = random_floats(L * N * H * dk, 11), k = random_floats(S * N * H * dk, 12), v = random_floats(S * N * H * dv, 13);
  auto out = OpTest("Attention")
                 .input(Tensor::f32({L, N, H * dk}, q))
                 .input(Tensor::f32({S, N, H * dk}, k))
                 .input(Tensor::f32({S, N, H * dv}, v))
                 .attr("num_heads", H)
                 .attr("scale", 0.7f)
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{L, N, H * dv}));
  EXPECT_TRUE(all_close(out[0].values<float>(), naive_attention(q, k, v, nullptr, L, S, N, H, dk, dv, 0.7f), 1e-6f, 1e-5f));
}

TEST(Attention, DefaultScaleAndBroadcastMask) {
  const int64_t L = 4, S = 4, N = 1, H = 4, dk = 2, dv = 2;
  const auto q = random_floats(L * N * H * dk, 21), k = random_floats(S * N * H * dk, 22), v = random_floats(S * N * H * dv, 23);
  std::vector<float> mask(L * S, 0.0f);
  for (int64_t i = 0; i < L; ++i)
    for (int64_t j = i + 1; j < S; ++j) mask[i * S + j] = -1e9f;  // causal
  auto out = OpTest("Attention")
                 .input(Tensor::f32({L, N, H * dk}, q))
                 .input(Tensor::f32({S, N, H * dk}, k))
                 .input(Tensor::f32({S, N, H * dv}, v))
                 .input(Tensor::f32({1, L, S}, mask))
                 .attr("num_heads", H)
                 .run();
  EXPECT_TRUE(all_close(out[0].values<float>(),
                        naive_attention(q, k, v, &mask, L, S, N, H, dk, dv, 1.0f / std::sqrt(2.0f)), 1e-6f, 1e-5f));
  // The first query sees only the first key: its output is that key's value.
  for (int64_t h = 0; h < H; ++h) {
    for (int64_t e = 0; e < dv; ++e) EXPECT_FLOAT_EQ(out[0].values<float>()[h * dv + e], v[h * dv + e]);
  }
}

TEST(Attention, Rejections) {
  auto make = [](Shape qs, Shape ks, Shape vs, int64_t heads) {
    OpTest t("Attention");
    t.input(Tensor::f32(qs, std::vector<float>(graph::numel(qs))))
        .input(Tensor::f32(ks, std::vector<float>(graph::numel(ks))))
        .input(Tensor::f32(vs, std::vector<float>(graph::numel(vs))))
        .attr("num_heads", heads);
    return t;
  };
  EXPECT_NO_THROW(make({2, 1, 4}, {3, 1, 4}, {3, 1, 6}, 2).build());
  EXPECT_THROW(make({2, 1, 4}, {3, 1, 4}, {3, 1, 6}, 0).build(), Error);   // no heads
  EXPECT_THROW(make({2, 1, 4}, {3, 1, 4}, {3, 1, 6}, 3).build(), Error);   // 4 does not split in 3
  EXPECT_THROW(make({2, 1, 4}, {3, 2, 4}, {3, 2, 6}, 2).build(), Error);   // batch differs
  EXPECT_THROW(make({2, 1, 4}, {3, 1, 4}, {4, 1, 6}, 2).build(), Error);   // K and V lengths differ
  EXPECT_THROW(make({2, 1, 4}, {3, 1, 2}, {3, 1, 6}, 2).build(), Error);   // Q and K embeddings differ
  EXPECT_THROW(make({2, 4}, {3, 4}, {3, 6}, 2).build(), Error);            // not rank 3
  EXPECT_THROW(make({2, 1, 4}, {3, 1, 4}, {3, 1, 6}, 2).input(Tensor::f32({2, 2}, std::vector<float>(4))).build(),
               Error);  // mask [2, 2] vs scores [2, 2, 3]
  EXPECT_THROW(OpTest("Attention")
                   .input(Tensor::f32({1, 1, 2}, {1, 2}))
                   .input(Tensor::f32({1, 1, 2}, {1, 2}))
                   .input(Tensor::f32({1, 1, 2}, {1, 2}))
                   .build(),
               Error);  // num_heads is required
}

}  // namespace
}  // namespace omni::testing
