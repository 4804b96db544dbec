// The SIMD flash-attention kernel (kernels/simd/attention.cpp) against the reference, on every
// ISA of this CPU: random shapes with odd sizes and key counts around the key tile (64),
// masks (per query and key, per batch-head and key with -inf entries, broadcast along keys),
// the policy decoder's shape, and fully masked rows (NaN, as the reference).
//
// Tolerance, per output element of query i, head h, value dim e. The kernel sums in float
// (with FMA) where the reference sums in double, and its exp is within 3e-7 relative. With
// A_i = max_j (scale * sum_d |q_id k_jd| + |mask_ij|) over the keys not masked out and
// V = max_j |v_je|, each score is off by at most (Dk + 2) u A_i, each softmax weight then by
// a relative 2 (Dk + 2) u A_i + 6 u, and the weighted mean, summed over Lk keys, by
//   |y - y_ref| <= V u (4 (Dk + 4) A_i + 2 (Lk + 8) + 32)      (u = 2^-24).
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "nn_optimized_test_util.h"

namespace omni::testing {
namespace {

constexpr const char* kVariant = "attention_f32_flash";

struct AttentionCase {
  int64_t seq_q, seq_k, batch, heads, key_dim, value_dim;
  enum Mask { kNone, kQueryKey, kHeadKey, kHeadQuery } mask = kNone;
};

void check(const AttentionCase& a, std::mt19937& rng, float scale = 0.0f) {
  SCOPED_TRACE("Lq " + std::to_string(a.seq_q) + " Lk " + std::to_string(a.seq_k) + " N " + std::to_string(a.batch) +
               " H " + std::to_string(a.heads) + " Dk " + std::to_string(a.key_dim) + " Dv " +
               std::to_string(a.value_dim) + " mask " + std::to_string(a.mask));
  const int64_t qk = a.heads * a.key_dim, vw = a.heads * a.value_dim, bh = a.batch * a.heads;
  const std::vector<float> q = random_floats(rng, a.seq_q * a.batch * qk);
  const std::vector<float> k = random_floats(rng, a.seq_k * a.batch * qk);
  const std::vector<float> v = random_floats(rng, a.seq_k * a.batch * vw);
  NodeCase c{"Attention"};
  c.input(Tensor::f32({a.seq_q, a.batch, qk}, q))
      .input(Tensor::f32({a.seq_k, a.batch, qk}, k))
      .input(Tensor::f32({a.seq_k, a.batch, vw}, v))
      .attr("num_heads", a.heads);
  if (scale != 0.0f) c.attr("scale", scale);
  const float s = scale != 0.0f ? scale : 1.0f / std::sqrt(static_cast<float>(a.key_dim));
  // The mask as [bh, Lq, Lk] for the tolerance, and the tensor given to the node.
  std::vector<float> full(static_cast<size_t>(bh * a.seq_q * a.seq_k), 0.0f);
  auto at = [&](int64_t b, int64_t i, int64_t j) -> float& {
    return full[static_cast<size_t>((b * a.seq_q + i) * a.seq_k + j)];
  };
  if (a.mask == AttentionCase::kQueryKey) {
    const std::vector<float> m = random_floats(rng, a.seq_q * a.seq_k, -2.0f, 2.0f);
    c.input(Tensor::f32({a.seq_q, a.seq_k}, m));
    for (int64_t b = 0; b < bh; ++b)
      for (int64_t i = 0; i < a.seq_q; ++i)
        for (int64_t j = 0; j < a.seq_k; ++j) at(b, i, j) = m[static_cast<size_t>(i * a.seq_k + j)];
  } else if (a.mask == AttentionCase::kHeadKey) {
    // Key padding: the first 70 keys and every third one masked out (but the last key kept).
    std::vector<float> m(static_cast<size_t>(bh * a.seq_k), 0.0f);
    for (int64_t b = 0; b < bh; ++b)
      for (int64_t j = 0; j + 1 < a.seq_k; ++j)
        if (j < 70 || j % 3 == 0) m[static_cast<size_t>(b * a.seq_k + j)] = -std::numeric_limits<float>::infinity();
    c.input(Tensor::f32({bh, 1, a.seq_k}, m));
    for (int64_t b = 0; b < bh; ++b)
      for (int64_t i = 0; i < a.seq_q; ++i)
        for (int64_t j = 0; j < a.seq_k; ++j) at(b, i, j) = m[static_cast<size_t>(b * a.seq_k + j)];
  } else if (a.mask == AttentionCase::kHeadQuery) {
    const std::vector<float> m = random_floats(rng, bh * a.seq_q, -3.0f, 3.0f);
    c.input(Tensor::f32({bh, a.seq_q, 1}, m));
    for (int64_t b = 0; b < bh; ++b)
      for (int64_t i = 0; i < a.seq_q; ++i)
        for (int64_t j = 0; j < a.seq_k; ++j) at(b, i, j) = m[static_cast<size_t>(b * a.seq_q + i)];
  }
  std::vector<double> tolerance(static_cast<size_t>(a.seq_q * a.batch * vw));
  const double u = kUnitRoundoff;
  for (int64_t i = 0; i < a.seq_q; ++i) {
    for (int64_t n = 0; n < a.batch; ++n) {
      for (int64_t h = 0; h < a.heads; ++h) {
        double bound = 0.0;
        for (int64_t j = 0; j < a.seq_k; ++j) {
          const float m = at(n * a.heads + h, i, j);
          if (std::isinf(m)) continue;
          double dot = 0.0;
          for (int64_t d = 0; d < a.key_dim; ++d) {
            dot += std::fabs(q[static_cast<size_t>((i * a.batch + n) * qk + h * a.key_dim + d)] *
                             k[static_cast<size_t>((j * a.batch + n) * qk + h * a.key_dim + d)]);
          }
          bound = std::max(bound, std::fabs(s) * dot + std::fabs(m));
        }
        for (int64_t e = 0; e < a.value_dim; ++e) {
          double vmax = 0.0;
          for (int64_t j = 0; j < a.seq_k; ++j) {
            vmax =
                std::max<double>(vmax, std::fabs(v[static_cast<size_t>((j * a.batch + n) * vw + h * a.value_dim + e)]));
          }
          tolerance[static_cast<size_t>((i * a.batch + n) * vw + h * a.value_dim + e)] =
              vmax * u * (4.0 * (a.key_dim + 4) * bound + 2.0 * (a.seq_k + 8) + 32.0) + 1e-30;
        }
      }
    }
  }
  expect_within(c, kVariant, tolerance);
}

TEST(AttentionOptimized, RandomShapes) {
  std::mt19937 rng(21);
  auto pick = [&](std::initializer_list<int64_t> options) {
    return *(options.begin() + std::uniform_int_distribution<size_t>(0, options.size() - 1)(rng));
  };
  for (int t = 0; t < 40; ++t) {
    AttentionCase a{pick({1, 3, 4, 7, 13, 50}),
                    pick({1, 3, 17, 63, 64, 65, 130, 241}),
                    pick({1, 2}),
                    pick({1, 3, 8}),
                    pick({1, 3, 8, 17, 64}),
                    pick({1, 5, 16, 33, 64})};
    a.mask = static_cast<AttentionCase::Mask>(pick({0, 1, 2, 3}));
    if (a.mask == AttentionCase::kHeadKey && a.seq_k < 2) a.mask = AttentionCase::kNone;
    check(a, rng, t % 5 == 0 ? 0.3f : 0.0f);
  }
}

// The OminiAdapt policy's decoder cross-attention: 50 queries over 3 views x 8 x 10 + 1 tokens.
TEST(AttentionOptimized, PolicyShape) {
  std::mt19937 rng(23);
  check({50, 241, 1, 8, 64, 64}, rng);
  check({241, 241, 1, 8, 64, 64}, rng);  // the encoder's self-attention
}

TEST(AttentionOptimized, FullyMaskedRowsGiveNaN) {
  std::vector<float> m(2 * 70, -std::numeric_limits<float>::infinity());
  for (int j = 0; j < 70; ++j) m[70 + j] = 0.0f;  // head 1 sees every key, head 0 none
  std::mt19937 rng(25);
  NodeCase c{"Attention"};
  c.input(random_tensor(rng, {5, 1, 2 * 8}))
      .input(random_tensor(rng, {70, 1, 2 * 8}))
      .input(random_tensor(rng, {70, 1, 2 * 4}));
  c.input(Tensor::f32({2, 1, 70}, m)).attr("num_heads", int64_t{2});
  const std::vector<float> expected = reference_output(c);
  std::vector<double> tolerance(expected.size(), 1e-5);
  expect_within(c, kVariant, tolerance);
  EXPECT_TRUE(std::isnan(expected[0]));
}

}  // namespace
}  // namespace omni::testing
