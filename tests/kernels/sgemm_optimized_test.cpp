// The packed GEMM driver and every float32 and bf16 micro-kernel this CPU runs (including those
// no op kernel picks by default), against a double-precision loop written here: odd
// sizes and tails of M, N and K, K across several K blocks, more than one macro tile,
// transposed operands, and every epilogue step. Tolerance: |got - exact| <= (K + 8) * 2^-24 * S
// with S the sum of the magnitudes of all terms of the element (the float error bound of a
// K-term sum plus the epilogue's few roundings), see optimized_test_util.h. For bf16 kernels
// "exact" is the product of the operands rounded to bfloat16 (nearest, ties to even): those
// products are exact in float32, so the same bound holds and a packing that truncated, or
// paired the wrong k, would be far outside it.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "gemm/sgemm.h"
#include "gemm/sgemm_microkernels.h"
#include "omni/kernels/half.h"
#include "op_test.h"

namespace omni::kernels::gemm {
namespace {

using omni::testing::random_floats;

struct Problem {
  int64_t m, n, k;
  bool trans_a = false, trans_b = false;
  bool row_scale = false, row_shift = false, col_shift = false, residual = false, relu = false;
  float residual_scale = 1.0f;
};

std::string describe(const Problem& p) {
  return "M=" + std::to_string(p.m) + " N=" + std::to_string(p.n) + " K=" + std::to_string(p.k) +
         (p.trans_a ? " A^T" : "") + (p.trans_b ? " B^T" : "") + (p.row_scale ? " scale" : "") +
         (p.row_shift ? " shift" : "") + (p.col_shift ? " colbias" : "") + (p.residual ? " residual" : "") +
         (p.relu ? " relu" : "");
}

void check(const SgemmMicroKernelInfo& uk, const Problem& p, uint32_t seed, bool prepacked, int threads) {
  SCOPED_TRACE(std::string(uk.name) + " " + describe(p) + (prepacked ? " prepacked" : "") + " threads " +
               std::to_string(threads));
  const std::vector<float> a = random_floats(static_cast<size_t>(p.m * p.k), seed);
  const std::vector<float> b = random_floats(static_cast<size_t>(p.k * p.n), seed + 1);
  const std::vector<float> scale = random_floats(static_cast<size_t>(p.m), seed + 2, 0.5f, 2.0f);
  const std::vector<float> shift = random_floats(static_cast<size_t>(p.m), seed + 3);
  const std::vector<float> col = random_floats(static_cast<size_t>(p.n), seed + 4);
  const int64_t ld_residual = p.n + 3;  // a row stride of its own
  const std::vector<float> res = random_floats(static_cast<size_t>(p.m * ld_residual), seed + 5);
  // A'[i][kk] and B'[kk][j] through their strides.
  const MatrixView av = p.trans_a ? MatrixView{a.data(), 1, p.m} : MatrixView{a.data(), p.k, 1};
  const MatrixView bv = p.trans_b ? MatrixView{b.data(), 1, p.k} : MatrixView{b.data(), p.n, 1};

  SgemmEpilogue ep;
  if (p.row_scale) ep.row_scale = scale.data();
  if (p.row_shift) ep.row_shift = shift.data();
  if (p.col_shift) ep.col_shift = col.data();
  if (p.residual) {
    ep.residual = res.data();
    ep.ld_residual = ld_residual;
    ep.residual_scale = p.residual_scale;
  }
  ep.relu = p.relu;

  const SgemmPlan plan(&uk, p.m, p.n, p.k);
  const int64_t ldc = p.n + 1;
  std::vector<float> c(static_cast<size_t>(p.m * ldc), 12345.0f);  // the padding column must stay
  AlignedFloats scratch(plan.packed_a_floats() + plan.packed_b_floats());
  AlignedFloats packed_b(plan.packed_b_floats());
  if (prepacked) plan.pack_b(bv, packed_b.data());
  sgemm(plan, av, nullptr, bv, prepacked ? packed_b.data() : nullptr, c.data(), ldc, ep, scratch.data(), threads);

  const bool bf16 = uk.operands == PackedOperands::kBf16Pairs;
  auto operand = [&](float x) { return bf16 ? BFloat16::from_float(x).to_float() : x; };
  const double u = std::ldexp(1.0, -24);
  int bad = 0;
  for (int64_t i = 0; i < p.m; ++i) {
    for (int64_t j = 0; j < p.n; ++j) {
      double acc = 0.0, mag = 0.0;
      for (int64_t kk = 0; kk < p.k; ++kk) {
        const double term = double(operand(av.at(i, kk))) * operand(bv.at(kk, j));
        acc += term;
        mag += std::fabs(term);
      }
      if (p.row_scale) acc *= scale[i], mag *= scale[i];
      if (p.row_shift) acc += shift[i], mag += std::fabs(shift[i]);
      if (p.col_shift) acc += col[j], mag += std::fabs(col[j]);
      if (p.residual) {
        acc += double(p.residual_scale) * res[i * ld_residual + j];
        mag += std::fabs(double(p.residual_scale) * res[i * ld_residual + j]);
      }
      if (p.relu) acc = std::max(acc, 0.0);
      const double got = c[i * ldc + j];
      if (!(std::fabs(got - acc) <= (p.k + 8) * u * mag + 1e-30) && ++bad <= 3) {
        ADD_FAILURE() << "C[" << i << "][" << j << "] = " << got << ", expected " << acc;
      }
    }
    EXPECT_EQ(c[i * ldc + p.n], 12345.0f) << "wrote past row " << i;
  }
  EXPECT_EQ(bad, 0);
}

// The float32 and bf16 micro-kernels this CPU runs. (The int8 ones take quantized operands and
// equal the int8 reference Gemm and Conv bitwise: gemm_optimized_test.cpp, conv_optimized_test.cpp.)
std::vector<const SgemmMicroKernelInfo*> runnable_microkernels() {
  std::vector<const SgemmMicroKernelInfo*> out;
  for (const SgemmMicroKernelInfo* uk : all_sgemm_microkernels()) {
    if (runs_here(*uk) && !is_quads(uk->operands)) out.push_back(uk);
  }
  return out;
}

TEST(Sgemm, EveryArchitectureHasAMicroKernel) {
#if defined(__x86_64__) || defined(__aarch64__)
  EXPECT_FALSE(runnable_microkernels().empty());
#endif
  for (Isa isa : available_isas()) {
    if (isa == Isa::kReference) continue;
    EXPECT_NE(sgemm_microkernel(isa), nullptr) << isa_name(isa);
    for (int64_t m : {1, 7, 64, 1000}) {
      const SgemmMicroKernelInfo* uk = sgemm_microkernel(isa, m);
      ASSERT_NE(uk, nullptr) << isa_name(isa) << " M " << m;
      EXPECT_EQ(uk->isa, isa) << uk->name;
      EXPECT_EQ(uk->operands, PackedOperands::kF32) << uk->name;
    }
  }
}

TEST(Sgemm, Bf16KernelsRunOnEveryX86IsaAndPreferVdpbf16ps) {
  for (Isa isa : available_isas()) {
    const SgemmMicroKernelInfo* uk = gemm_microkernel(isa, PackedOperands::kBf16Pairs, 64);
#if defined(__x86_64__)
    if (isa == Isa::kReference) continue;
    ASSERT_NE(uk, nullptr) << isa_name(isa);
    EXPECT_EQ(uk->isa, isa) << uk->name;
    EXPECT_EQ(uk->operands, PackedOperands::kBf16Pairs) << uk->name;
    EXPECT_TRUE(runs_here(*uk)) << uk->name;
    EXPECT_EQ(uk->needs_avx512_bf16, isa == Isa::kAvx512 && cpu_features().avx512_bf16) << uk->name;
#else
    EXPECT_EQ(uk, nullptr) << isa_name(isa);
#endif
  }
}

TEST(Sgemm, Bf16RoundsOperandsToNearestEven) {
  // 1 + 2^-8 + 2^-9 rounds up to 1 + 2^-7 in bfloat16 (7 fraction bits); 1 + 2^-8 is a tie and
  // rounds to even, 1. With B = 1 (exact), C is the sum of A's rounded values.
  const float a[3] = {1.0f + 0x1p-8f + 0x1p-9f, 1.0f + 0x1p-8f, -3.0f};
  const float b[3] = {1.0f, 1.0f, 1.0f};
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    if (uk->operands != PackedOperands::kBf16Pairs) continue;
    const SgemmPlan plan(uk, 1, 1, 3);
    AlignedFloats scratch(plan.packed_a_floats() + plan.packed_b_floats());
    float c = 0.0f;
    sgemm(plan, {a, 3, 1}, nullptr, {b, 1, 1}, nullptr, &c, 1, {}, scratch.data(), 1);
    EXPECT_EQ(c, (1.0f + 0x1p-7f) + 1.0f - 3.0f) << uk->name;
  }
}

// Values that test a bf16 rounding bit for bit against BFloat16::from_float: ties both ways,
// values that round up into the next binade and to inf, signed zeros, denormals, infinities,
// NaNs with payloads in the low bits only, then random values; as (even, odd) pairs.
std::pair<std::vector<float>, std::vector<float>> bf16_rounding_cases() {
  std::vector<float> specials = {0.0f, -0.0f, 1.0f + 0x1p-8f, 1.0f + 0x1p-8f + 0x1p-7f, 1.0f + 0x1p-8f + 0x1p-9f,
                                 0x1.fffffep0f, 3.4028235e38f, -3.4028235e38f, 1e-40f, -1e-45f,
                                 std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  for (uint32_t bits : {0x7f800001u, 0xff800001u, 0x7fc00000u, 0x7fbfffffu}) {
    specials.push_back(std::bit_cast<float>(bits));  // NaNs: payload in the low bits only, signalling, quiet
  }
  const std::vector<float> random = random_floats(256, 7);
  std::vector<float> even = specials, odd(specials.rbegin(), specials.rend());
  even.insert(even.end(), random.begin(), random.begin() + 128);
  odd.insert(odd.end(), random.begin() + 128, random.end());
  return {even, odd};
}

uint32_t bf16_word(float even, float odd) {
  return static_cast<uint32_t>(BFloat16::from_float(even).bits) |
         static_cast<uint32_t>(BFloat16::from_float(odd).bits) << 16;
}

TEST(Sgemm, Bf16PackingInVectorsRoundsAsTheScalarRule) {
  // Every bf16 kernel's vector packing of two rows of k, at every length up to three vectors,
  // so whole vectors and every partial tail are used.
  const auto [even, odd] = bf16_rounding_cases();
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    if (uk->operands != PackedOperands::kBf16Pairs) continue;
    ASSERT_NE(uk->pack_pairs, nullptr) << uk->name;
    for (size_t offset : {size_t{0}, size_t{40}, size_t{90}}) {
      for (size_t n = 1; n <= 48; ++n) {
        std::vector<float> out(n + 1, 12345.0f);
        uk->pack_pairs(even.data() + offset, odd.data() + offset, n, out.data());
        for (size_t i = 0; i < n; ++i) {
          ASSERT_EQ(std::bit_cast<uint32_t>(out[i]), bf16_word(even[offset + i], odd[offset + i]))
              << uk->name << " n " << n << " word " << i << ": " << even[offset + i] << ", " << odd[offset + i];
        }
        EXPECT_EQ(out[n], 12345.0f) << uk->name << " wrote past " << n << " words";
      }
    }
  }
}

TEST(Sgemm, Bf16RowPackingInVectorsRoundsAsTheScalarRule) {
  // The same for one row along k (pairs of neighbours), with an even and an odd number of
  // floats (the last pair's second value then zero), never reading or writing past them.
  const auto [even, odd] = bf16_rounding_cases();
  std::vector<float> row;
  for (size_t i = 0; i < even.size(); ++i) row.insert(row.end(), {even[i], odd[i]});
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    if (uk->operands != PackedOperands::kBf16Pairs) continue;
    ASSERT_NE(uk->pack_row_pairs, nullptr) << uk->name;
    for (size_t offset : {size_t{0}, size_t{40}, size_t{90}}) {
      for (size_t n = 1; n <= 48; ++n) {
        for (size_t floats : {2 * n, 2 * n - 1}) {
          // Exactly `floats` values on the heap: AddressSanitizer reports a plain read past them.
          const std::vector<float> in(row.begin() + 2 * offset, row.begin() + 2 * offset + floats);
          std::vector<float> out(n + 1, 12345.0f);
          uk->pack_row_pairs(in.data(), floats, n, out.data());
          for (size_t i = 0; i < n; ++i) {
            const float second = 2 * i + 1 < floats ? in[2 * i + 1] : 0.0f;
            ASSERT_EQ(std::bit_cast<uint32_t>(out[i]), bf16_word(in[2 * i], second))
                << uk->name << " n " << n << " floats " << floats << " word " << i;
          }
          EXPECT_EQ(out[n], 12345.0f) << uk->name << " wrote past " << n << " words";
        }
      }
    }
  }
}

TEST(Sgemm, OddSizesAndTails) {
  const int64_t sizes[] = {1, 3, 7, 13, 17, 33};
  uint32_t seed = 1;
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    for (int64_t m : sizes)
      for (int64_t n : sizes)
        for (int64_t k : {int64_t{1}, int64_t{7}, int64_t{31}}) check(*uk, {m, n, k}, seed++, false, 1);
  }
}

TEST(Sgemm, ManyKBlocksAndMacroTiles) {
  // Sizes stay modest: under qemu every FMA is emulated.
  uint32_t seed = 100;
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    // K over three K blocks with a tail; M and N over several macro tiles with tails.
    const int64_t k = 2 * uk->kc + 5;
    check(*uk, {2 * uk->mr + 5, 3 * uk->nr + 3, k}, seed++, false, 2);
    check(*uk, {2 * uk->mr + 5, 3 * uk->nr + 3, k}, seed++, true, 1);
    check(*uk, {uk->mc + 1, uk->nc + 1, 9}, seed++, true, 2);  // the largest macro tiles
  }
}

TEST(Sgemm, PlanSplitsSmallGemmsIntoTasks) {
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    EXPECT_GE(SgemmPlan(uk, 512, 49, 4608).tiles(), 8) << uk->name;  // ResNet18's layer4 conv
    EXPECT_EQ(SgemmPlan(uk, 1, 1, 1).tiles(), 1) << uk->name;
    const SgemmPlan big(uk, 4 * uk->mc, 4 * uk->nc, 64);
    EXPECT_EQ(big.mc(), uk->mc);
    EXPECT_EQ(big.nc(), uk->nc);
  }
}

TEST(Sgemm, TransposedOperands) {
  uint32_t seed = 200;
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    for (bool ta : {false, true})
      for (bool tb : {false, true}) check(*uk, {.m = 17, .n = 33, .k = 65, .trans_a = ta, .trans_b = tb}, seed++, tb, 2);
  }
}

TEST(Sgemm, EpilogueSteps) {
  uint32_t seed = 300;
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    const int64_t k = uk->kc + 9;  // two K blocks: the epilogue runs once, on the last
    for (int mask = 0; mask < 32; ++mask) {
      Problem p{.m = 13, .n = 35, .k = k};
      p.row_scale = mask & 1;
      p.row_shift = mask & 2;
      p.col_shift = mask & 4;
      p.residual = mask & 8;
      p.relu = mask & 16;
      p.residual_scale = mask & 1 ? -0.5f : 1.0f;
      check(*uk, p, seed++, false, 1);
    }
  }
}

TEST(Sgemm, EmptyKWritesTheEpilogue) {
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    check(*uk, {.m = 7, .n = 9, .k = 0, .row_shift = true, .col_shift = true}, 400, false, 1);
  }
}

TEST(Sgemm, BitwiseSameForOneAndTwoThreads) {
  for (const SgemmMicroKernelInfo* uk : runnable_microkernels()) {
    SCOPED_TRACE(uk->name);
    const int64_t m = 3 * uk->mr + 1, n = 5 * uk->nr + 3, k = uk->kc + 3;
    const SgemmPlan plan(uk, m, n, k);
    const std::vector<float> a = random_floats(static_cast<size_t>(m * k), 7);
    const std::vector<float> b = random_floats(static_cast<size_t>(k * n), 8);
    const std::vector<float> shift = random_floats(static_cast<size_t>(m), 9);
    SgemmEpilogue ep;
    ep.row_shift = shift.data();
    ep.relu = true;
    AlignedFloats scratch(plan.packed_a_floats() + plan.packed_b_floats());
    std::vector<float> one(static_cast<size_t>(m * n)), two(one.size()), again(one.size());
    sgemm(plan, {a.data(), k, 1}, nullptr, {b.data(), n, 1}, nullptr, one.data(), n, ep, scratch.data(), 1);
    sgemm(plan, {a.data(), k, 1}, nullptr, {b.data(), n, 1}, nullptr, two.data(), n, ep, scratch.data(), 2);
    sgemm(plan, {a.data(), k, 1}, nullptr, {b.data(), n, 1}, nullptr, again.data(), n, ep, scratch.data(), 2);
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(two.data(), again.data(), one.size() * sizeof(float)));
  }
}

}  // namespace
}  // namespace omni::kernels::gemm
