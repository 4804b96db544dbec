// The SIMD elementwise kernels (kernels/simd/elementwise.cpp) against the reference, on every
// ISA of this CPU. Tolerances: Add, Sub, Mul, Div, AddRelu and Relu do the reference's one
// IEEE operation per element, so they must be bitwise equal (tolerance 0); Sigmoid is within
// y (3e-7 + 3u) and Exp within 3e-7 y (simd::exp's bound, here measured over its whole range)
// plus 2^-149 where the result is denormal.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "nn_optimized_test_util.h"

namespace omni::testing {
namespace {

constexpr const char* kVariant = "elementwise_f32_simd";

struct ShapePair {
  graph::Shape a, b;
};

// Same shape, one value, per channel, last-dims bias, a block in the middle, both ways round,
// both operands broadcast (outer products, CBAM's per-view spatial gate); sizes with tails.
const ShapePair kPairs[] = {
    {{2, 3, 7, 13}, {2, 3, 7, 13}},
    {{8193}, {8193}},
    {{2, 16, 7, 9}, {16, 1, 1}},
    {{16, 1, 1}, {2, 16, 7, 9}},
    {{1, 64, 56, 56}, {1, 64, 1, 1}},
    {{50, 512}, {512}},
    {{512}, {50, 512}},
    {{3, 17}, {1}},
    {{1}, {3, 17}},
    {{2, 3, 5, 7}, {3, 5, 1}},
    {{33}, {}},
    {{1, 1}, {1, 1}},
    {{4, 1}, {1, 5}},
    {{3, 4, 5}, {3, 1, 5}},
    {{3, 64, 7, 9}, {3, 1, 7, 9}},
    {{3, 64, 7, 9}, {3, 64, 1, 1}},
    {{2, 1, 5}, {1, 3, 1}},
    {{0, 3}, {3}},
};

TEST(ElementwiseOptimized, BinaryOpsMatchBitwise) {
  std::mt19937 rng(41);
  for (const char* op : {"Add", "Sub", "Mul", "Div", "AddRelu"}) {
    for (const ShapePair& p : kPairs) {
      SCOPED_TRACE(std::string(op) + " " + graph::to_string(p.a) + " with " + graph::to_string(p.b));
      NodeCase c{op};
      c.input(random_tensor(rng, p.a, -2.0f, 2.0f)).input(random_tensor(rng, p.b, 0.5f, 2.0f));
      const size_t n = reference_output(c).size();
      expect_within(c, kVariant, std::vector<double>(n, 0.0));
    }
  }
}

TEST(ElementwiseOptimized, DeclinesOtherDtypes) {
  NodeCase ints{"Add"};
  ints.input(Tensor::i64({3}, {1, 2, 3})).input(Tensor::i64({3}, {4, 5, 6}));
  EXPECT_EQ(chosen_kernel(ints), "ref");
}

TEST(ElementwiseOptimized, ReluAndSigmoid) {
  std::mt19937 rng(45);
  for (int64_t n : {1, 3, 7, 13, 17, 33, 1000, 40000}) {
    std::vector<float> x = random_floats(rng, n, -20.0f, 20.0f);
    x[0] = std::numeric_limits<float>::quiet_NaN();
    const Tensor t = Tensor::f32({n}, x);
    expect_within(NodeCase{"Relu"}.input(t), kVariant, std::vector<double>(static_cast<size_t>(n), 0.0));
    NodeCase sigmoid{"Sigmoid"};
    sigmoid.input(t);
    const std::vector<float> y = reference_output(sigmoid);
    std::vector<double> tol(y.size());
    for (size_t i = 0; i < y.size(); ++i) tol[i] = std::fabs(y[i]) * (3e-7 + 3 * kUnitRoundoff);
    expect_within(sigmoid, kVariant, tol);
  }
}

// simd::exp over its whole range, and at the specials; prints the largest relative error.
TEST(ElementwiseOptimized, ExpWithinDocumentedError) {
  std::vector<float> x;
  for (int i = 0; i <= 200000; ++i) x.push_back(-104.0f + 193.0f * static_cast<float>(i) / 200000.0f);
  for (float s : {0.0f, -0.0f, 1e-8f, -1e-8f, 88.72f, 88.73f, -87.33f, -103.9f, -104.5f}) x.push_back(s);
  x.push_back(std::numeric_limits<float>::infinity());
  x.push_back(-std::numeric_limits<float>::infinity());
  x.push_back(std::numeric_limits<float>::quiet_NaN());
  NodeCase c{"Exp"};
  c.input(Tensor::f32({static_cast<int64_t>(x.size())}, x));
  const std::vector<float> y = reference_output(c);
  std::vector<double> tol(y.size());
  for (size_t i = 0; i < y.size(); ++i) tol[i] = 3e-7 * std::fabs(y[i]) + std::ldexp(1.0, -149);
  expect_within(c, kVariant, tol);
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    const std::vector<float> got = c.make().run(1, fastest(1))[0].values<float>();
    double worst = 0;
    for (size_t i = 0; i < y.size(); ++i) {
      if (std::isfinite(y[i]) && y[i] >= std::numeric_limits<float>::min()) {
        worst = std::max(worst, std::fabs(static_cast<double>(got[i]) - y[i]) / y[i]);
      }
    }
    std::printf("simd exp (%s): largest relative error %.3g for results >= FLT_MIN\n",
                std::string(kernels::isa_name(isa)).c_str(), worst);
  }
}

}  // namespace
}  // namespace omni::testing
