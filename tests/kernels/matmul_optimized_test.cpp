// The packed MatMul kernel against the reference MatMul on every ISA of this CPU: 2-D, 1-D
// operands, batches folded into M (constant B without batch dims), broadcast batches, and
// runtime B (attention-style products); and its bf16 form (Precision::kBf16). Tolerance and
// determinism: optimized_test_util.h.
#include <gtest/gtest.h>

#include "optimized_test_util.h"

namespace omni::testing {
namespace {

void expect_case(const Shape& a, const Shape& b, bool constant_b, uint32_t seed,
                 kernels::Precision precision = kernels::Precision::kFloat32) {
  SCOPED_TRACE(std::string(kernels::precision_name(precision)) + " A " + graph::to_string(a) + " B " +
               graph::to_string(b) + (constant_b ? " constant" : " runtime"));
  NodeCase c{.op = "MatMul"};
  c.input(Tensor::f32(a, random_floats(static_cast<size_t>(graph::numel(a)), seed)));
  Tensor tb = Tensor::f32(b, random_floats(static_cast<size_t>(graph::numel(b)), seed + 1));
  constant_b ? c.constant(tb) : c.input(tb);
  expect_matches_reference(c, a.back(), precision == kernels::Precision::kBf16 ? "matmul_bf16_packed" : "matmul_f32_packed",
                           precision);
}

TEST(MatMulOptimized, Bf16) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "bf16 kernels are x86's; elsewhere a bf16 session runs float32 (Session tests)";
#endif
  const auto bf16 = kernels::Precision::kBf16;
  expect_case({7, 31}, {31, 13}, true, 300, bf16);
  expect_case({2, 7, 33}, {33, 65}, true, 302, bf16);       // batches folded into rows
  expect_case({2, 3, 5, 8}, {2, 3, 8, 6}, false, 304, bf16);  // attention-style: runtime B per batch
  expect_case({9}, {2, 9, 6}, false, 306, bf16);
}

TEST(MatMulOptimized, OddSizesAndTails) {
  uint32_t seed = 1;
  for (int64_t m : {1, 7, 17, 33})
    for (int64_t n : {1, 3, 13, 65})
      for (int64_t k : {1, 17, 31}) expect_case({m, k}, {k, n}, (m + n) % 2 == 0, seed++ * 2);
}

TEST(MatMulOptimized, VectorOperands) {
  expect_case({9}, {9, 5}, true, 100);
  expect_case({4, 9}, {9}, true, 102);
  expect_case({2, 3, 9}, {9}, false, 104);
  expect_case({9}, {2, 9, 6}, false, 106);
}

TEST(MatMulOptimized, BatchesFoldedIntoRows) {
  // Transformer linear layers: [B, T, K] x constant [K, N].
  expect_case({2, 7, 33}, {33, 65}, true, 200);
  expect_case({3, 2, 5, 300}, {300, 17}, true, 202);
}

TEST(MatMulOptimized, BroadcastBatches) {
  expect_case({2, 3, 7, 13}, {2, 3, 13, 9}, false, 300);  // attention-style, both at run time
  expect_case({2, 1, 7, 13}, {1, 3, 13, 9}, false, 302);
  expect_case({7, 13}, {4, 13, 9}, true, 304);  // constant batched B
  expect_case({3, 7, 13}, {1, 13, 9}, true, 306);
  expect_case({2, 1, 17, 70}, {3, 70, 33}, false, 308);
}

TEST(MatMulOptimized, FallsBackWithoutSimd) {
  ScopedIsaCap reference(Isa::kReference);
  NodeCase c{.op = "MatMul"};
  c.input(Tensor::f32({2, 3}, random_floats(6, 1))).constant(Tensor::f32({3, 4}, random_floats(12, 2)));
  EXPECT_EQ(chosen_kernel(c), "ref");
}

}  // namespace
}  // namespace omni::testing
