// Helpers of the SIMD kernel tests (pool, attention, norm, elementwise _optimized_test.cpp),
// on top of optimized_test_util.h: random tensors, and a check against the reference with a
// tolerance per element that the test derives for its kernel (the GEMM-shaped bound of
// expect_matches_reference does not fit normalizations and softmaxes).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "optimized_test_util.h"

namespace omni::testing {

inline std::vector<float> random_floats(std::mt19937& rng, int64_t n, float lo = -1.0f, float hi = 1.0f) {
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> v(static_cast<size_t>(n));
  for (float& x : v) x = dist(rng);
  return v;
}

inline Tensor random_tensor(std::mt19937& rng, graph::Shape shape, float lo = -1.0f, float hi = 1.0f) {
  const std::vector<float> v = random_floats(rng, graph::numel(shape), lo, hi);
  return Tensor::f32(std::move(shape), v);
}

// Output `output` of the reference kernels.
inline std::vector<float> reference_output(const NodeCase& c, size_t num_outputs = 1, size_t output = 0) {
  return c.make().run(num_outputs)[output].values<float>();
}

// On every optimized ISA: the chosen kernel names the ISA and contains `variant`; every output
// of 1 and 2 threads agrees bitwise; output `output` is within tolerance[i] of the reference
// at every i (NaN only where the reference has NaN; equal infinities match).
inline void expect_within(const NodeCase& c, const std::string& variant, const std::vector<double>& tolerance,
                          size_t num_outputs = 1, size_t output = 0) {
  const std::vector<float> expected = reference_output(c, num_outputs, output);
  ASSERT_EQ(tolerance.size(), expected.size());
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    const std::string kernel = chosen_kernel(c);
    EXPECT_NE(kernel.find(std::string(kernels::isa_name(isa))), std::string::npos) << "chose " << kernel;
    EXPECT_NE(kernel.find(variant), std::string::npos) << "chose " << kernel << ", expected a " << variant << " kernel";
    const std::vector<Tensor> one = c.make().run(num_outputs, fastest(1));
    for (int threads = 2; threads <= kMaxTestThreads; ++threads) {
      const std::vector<Tensor> many = c.make().run(num_outputs, fastest(threads));
      for (size_t o = 0; o < num_outputs; ++o)
        EXPECT_EQ(one[o].bytes, many[o].bytes) << "1 and " << threads << " threads differ, output " << o;
    }
    const std::vector<float> actual = one[output].values<float>();
    ASSERT_EQ(actual.size(), expected.size());
    size_t bad = 0;
    for (size_t i = 0; i < actual.size(); ++i) {
      const bool ok =
          std::isnan(expected[i])
              ? std::isnan(actual[i])
              : actual[i] == expected[i] || std::fabs(static_cast<double>(actual[i]) - expected[i]) <= tolerance[i];
      if (!ok && ++bad <= 3) {
        ADD_FAILURE() << "at " << i << ": " << actual[i] << " vs reference " << expected[i] << " (tolerance "
                      << tolerance[i] << ")";
      }
    }
    EXPECT_EQ(bad, 0u) << "elements outside the tolerance";
  }
}

inline constexpr double kUnitRoundoff = 5.9604644775390625e-08;  // 2^-24

}  // namespace omni::testing
