// The packed Gemm kernel against the reference Gemm on every ISA of this CPU: odd sizes and
// tails of M, N, K, both transposes, alpha / beta, every shape of C, constant or runtime
// operands; and its bf16 form (Precision::kBf16) on the same cases. Tolerance and determinism
// checks: optimized_test_util.h. Its int8 form (Precision::kInt8) computes exact integer sums,
// so it equals the int8 reference Gemm bitwise; and that reference is within the rounding of
// its quantized operands of the float32 Gemm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "optimized_test_util.h"

namespace omni::testing {
namespace {

struct GemmCase {
  int64_t m = 3, n = 5, k = 7;
  bool trans_a = false, trans_b = false;
  float alpha = 1.0f, beta = 1.0f;
  Shape c;  // C's shape; `no_c` for none
  bool no_c = true;
  bool constant_a = false, constant_b = true;
};

std::string describe(const GemmCase& p, kernels::Precision precision) {
  return std::string(kernels::precision_name(precision)) + " M" + std::to_string(p.m) + " N" + std::to_string(p.n) +
         " K" + std::to_string(p.k) + (p.trans_a ? " A^T" : "") + (p.trans_b ? " B^T" : "") + " alpha " +
         std::to_string(p.alpha) + " beta " + std::to_string(p.beta) +
         (p.no_c ? " no C" : " C " + graph::to_string(p.c));
}

NodeCase gemm_node(const GemmCase& p, uint32_t seed) {
  NodeCase c{.op = "Gemm"};
  const Shape a = p.trans_a ? Shape{p.k, p.m} : Shape{p.m, p.k};
  const Shape b = p.trans_b ? Shape{p.n, p.k} : Shape{p.k, p.n};
  Tensor ta = Tensor::f32(a, random_floats(static_cast<size_t>(p.m * p.k), seed));
  Tensor tb = Tensor::f32(b, random_floats(static_cast<size_t>(p.k * p.n), seed + 1));
  p.constant_a ? c.constant(ta) : c.input(ta);
  p.constant_b ? c.constant(tb) : c.input(tb);
  if (!p.no_c) c.input(Tensor::f32(p.c, random_floats(static_cast<size_t>(graph::numel(p.c)), seed + 2)));
  c.attr("transA", int64_t{p.trans_a}).attr("transB", int64_t{p.trans_b});
  c.attr("alpha", p.alpha).attr("beta", p.beta);
  return c;
}

void expect_case(const GemmCase& p, uint32_t seed, kernels::Precision precision = kernels::Precision::kFloat32) {
  SCOPED_TRACE(describe(p, precision));
  const NodeCase c = gemm_node(p, seed);
  expect_matches_reference(c, p.k, precision == kernels::Precision::kBf16 ? "gemm_bf16_packed" : "gemm_f32_packed",
                           precision);
}

TEST(GemmOptimized, OddSizesAndTails) {
  uint32_t seed = 1;
  for (int64_t m : {1, 3, 13, 33})
    for (int64_t n : {1, 7, 17, 65})
      for (int64_t k : {1, 13, 31}) expect_case({.m = m, .n = n, .k = k}, seed++ * 3);
}

TEST(GemmOptimized, LinearLayers) {
  // PyTorch's Linear: transB = 1, C = bias [N]; K over more than one K block.
  uint32_t seed = 100;
  for (int64_t m : {1, 7, 65})
    expect_case({.m = m, .n = 70, .k = 300, .trans_b = true, .c = {70}, .no_c = false}, seed++ * 3);
  expect_case({.m = 130, .n = 300, .k = 33, .trans_b = true, .c = {300}, .no_c = false}, seed++ * 3);
}

TEST(GemmOptimized, TransposesAlphaBetaAndCShapes) {
  uint32_t seed = 200;
  const int64_t m = 13, n = 17;
  const std::vector<Shape> c_shapes = {{}, {1}, {n}, {1, n}, {m, 1}, {m, n}, {1, 1}};
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (const Shape& cs : c_shapes) {
        expect_case({.m = m, .n = n, .k = 33, .trans_a = ta, .trans_b = tb, .alpha = 0.5f, .beta = -2.0f, .c = cs,
                     .no_c = false},
                    seed++ * 3);
        expect_case({.m = m, .n = n, .k = 9, .trans_a = ta, .trans_b = tb, .c = cs, .no_c = false}, seed++ * 3);
      }
  expect_case({.m = 1, .n = 1, .k = 5, .c = {1}, .no_c = false}, seed++ * 3);
  expect_case({.m = 5, .n = 1, .k = 5, .beta = 3.0f, .c = {5, 1}, .no_c = false}, seed++ * 3);
}

TEST(GemmOptimized, ConstantAndRuntimeOperands) {
  uint32_t seed = 300;
  for (bool ca : {false, true})
    for (bool cb : {false, true}) {
      expect_case({.m = 20, .n = 40, .k = 24, .c = {40}, .no_c = false, .constant_a = ca, .constant_b = cb}, seed++ * 3);
    }
}

TEST(GemmOptimized, Bf16) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "bf16 kernels are x86's; elsewhere a bf16 session runs float32 (Session tests)";
#endif
  uint32_t seed = 400;
  for (int64_t m : {1, 13, 33})
    for (int64_t k : {1, 2, 13, 300}) {  // odd K: the last pair's second half is padding
      expect_case({.m = m, .n = 17, .k = k, .trans_b = true, .c = {17}, .no_c = false}, seed++ * 3,
                  kernels::Precision::kBf16);
    }
  expect_case({.m = 13, .n = 17, .k = 33, .trans_a = true, .alpha = 0.5f, .beta = -2.0f, .c = {13, 17}, .no_c = false,
               .constant_a = true, .constant_b = false},
              seed++ * 3, kernels::Precision::kBf16);
}

void expect_int8_case(const GemmCase& p, uint32_t seed, float headroom = 1.0f) {
  SCOPED_TRACE(describe(p, kernels::Precision::kInt8) + " headroom " + std::to_string(headroom));
  expect_int8_matches_reference(with_input_scale(gemm_node(p, seed), headroom), "gemm_qs8_packed");
}

TEST(GemmOptimized, Int8EqualsTheInt8ReferenceBitwise) {
  uint32_t seed = 500;
  for (int64_t m : {1, 13, 33})
    for (int64_t k : {1, 3, 4, 13, 300, 2100})  // K % 4 != 0: the last quad is padding; 2100: two K blocks
      for (int64_t n : {1, 17, 70}) {
        expect_int8_case({.m = m, .n = n, .k = k, .trans_b = true, .c = {n}, .no_c = false}, seed++ * 3);
      }
  const int64_t m = 13, n = 17;
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (const Shape& cs : std::vector<Shape>{{}, {n}, {m, 1}, {m, n}}) {
        expect_int8_case({.m = m,
                          .n = n,
                          .k = 33,
                          .trans_a = ta,
                          .trans_b = tb,
                          .alpha = 0.5f,
                          .beta = -2.0f,
                          .c = cs,
                          .no_c = false},
                         seed++ * 3);
      }
  expect_int8_case({.m = 20, .n = 40, .k = 24}, seed++ * 3, 0.5f);  // half of A's range clamps
  // Several macro tiles each way and K blocks (the driver's edges, as sgemm_optimized_test has
  // them for the float kernels).
  expect_int8_case({.m = 250, .n = 70, .k = 2100, .trans_b = true, .c = {70}, .no_c = false}, seed++ * 3);
}

TEST(GemmOptimized, Int8ReferenceIsWithinItsQuantizationOfFloat32) {
  // Quantizing moves each element of A by at most s_x / 2 and of column n of B by at most
  // s_w[n] / 2, so each product a * w by at most |a| s_w / 2 + |w| s_x / 2 + s_x s_w / 4; the
  // float32 sum adds its own rounding (the Gemm tolerance of optimized_test_util.h).
  const GemmCase p{.m = 9, .n = 11, .k = 50, .trans_b = true};
  const NodeCase c = with_input_scale(gemm_node(p, 7));
  const std::vector<float> a = c.inputs[0].tensor->values<float>();
  const std::vector<float> b = c.inputs[1].tensor->values<float>();  // [N, K] (transB)
  const float s_x = std::get<float>(c.attrs.at("input_scale"));
  const std::vector<float> exact = c.make().run()[0].values<float>();
  const std::vector<float> int8 = c.make().run(1, int8_reference())[0].values<float>();
  for (int64_t n = 0; n < p.n; ++n) {
    float w_max = 0.0f;
    for (int64_t k = 0; k < p.k; ++k) w_max = std::max(w_max, std::fabs(b[n * p.k + k]));
    const double s_w = kernels::int8_scale(w_max);
    for (int64_t m = 0; m < p.m; ++m) {
      double bound = 0.0, magnitude = 0.0;
      for (int64_t k = 0; k < p.k; ++k) {
        const double x = std::fabs(a[m * p.k + k]), w = std::fabs(b[n * p.k + k]);
        bound += x * s_w / 2 + w * s_x / 2 + s_x * s_w / 4;
        magnitude += x * w;
      }
      bound += (2.0 * p.k + 8.0) * std::ldexp(1.0, -24) * magnitude;
      const size_t i = static_cast<size_t>(m * p.n + n);
      EXPECT_LE(std::fabs(int8[i] - exact[i]), bound) << "at " << m << ", " << n;
      EXPECT_NE(int8[i], exact[i]) << "at " << m << ", " << n << ": not quantized";
    }
  }
}

TEST(GemmOptimized, FallsBackWithoutSimd) {
  ScopedIsaCap reference(Isa::kReference);
  NodeCase c{.op = "Gemm"};
  c.input(Tensor::f32({2, 3}, random_floats(6, 1))).constant(Tensor::f32({3, 4}, random_floats(12, 2)));
  EXPECT_EQ(chosen_kernel(c), "ref");
}

}  // namespace
}  // namespace omni::testing
