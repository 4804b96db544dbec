// The SIMD LayerNormalization, Softmax and BatchNormalization kernels (kernels/simd/norm.cpp)
// against the reference, on every ISA of this CPU, on random shapes with odd row lengths.
// Tolerances (u = 2^-24; the kernels sum in float where the reference sums in double):
//   LayerNorm, row of n, mean|x| = A, inv_std s:  Y: u ((n + 4) A s |scale_j| + (n + 8) |y - b_j|
//     + 4 |y| + 4 |b_j|);  Mean: u ((n + 4) A + |mean|);  InvStdDev: (n + 8) u s.
//   Softmax, row of n: y (6e-7 + (n + 8) u)  (simd::exp is within 3e-7 relative, twice).
//   BatchNorm: u (4 |(x - mean) gain| + 2 |y|) (the same operations, maybe contracted).
#include <gtest/gtest.h>

#include <random>

#include "nn_optimized_test_util.h"

namespace omni::testing {
namespace {

void check_layer_norm(std::mt19937& rng, const graph::Shape& shape, int64_t axis, bool scalar_scale, int bias_kind,
                      size_t outputs) {
  SCOPED_TRACE("LayerNorm X " + graph::to_string(shape) + " axis " + std::to_string(axis));
  const int64_t rank = static_cast<int64_t>(shape.size());
  const int64_t a = axis < 0 ? axis + rank : axis;
  const graph::Shape normalized(shape.begin() + a, shape.end());
  const int64_t n = graph::numel(normalized);
  const int64_t rows = graph::numel(shape) / n;
  const std::vector<float> x = random_floats(rng, rows * n, -2.0f, 3.0f);
  const std::vector<float> scale = random_floats(rng, scalar_scale ? 1 : n, -2.0f, 2.0f);
  const std::vector<float> bias = random_floats(rng, bias_kind == 2 ? 1 : n, -1.0f, 1.0f);
  NodeCase c{"LayerNormalization"};
  c.input(Tensor::f32(shape, x)).input(Tensor::f32(scalar_scale ? graph::Shape{1} : normalized, scale));
  if (bias_kind == 0) {
    c.no_input();
  } else {
    c.input(Tensor::f32(bias_kind == 2 ? graph::Shape{1} : normalized, bias));
  }
  c.attr("axis", axis);
  const std::vector<float> y = reference_output(c, outputs, 0);
  std::vector<double> tol_y(y.size()), tol_mean(static_cast<size_t>(rows)), tol_inv(static_cast<size_t>(rows));
  const double u = kUnitRoundoff;
  for (int64_t r = 0; r < rows; ++r) {
    double sum = 0, abs_sum = 0;
    for (int64_t j = 0; j < n; ++j)
      sum += x[static_cast<size_t>(r * n + j)], abs_sum += std::fabs(x[static_cast<size_t>(r * n + j)]);
    const double mean = sum / n, mean_abs = abs_sum / n;
    double squares = 0;
    for (int64_t j = 0; j < n; ++j) squares += std::pow(x[static_cast<size_t>(r * n + j)] - mean, 2);
    const double inv = 1.0 / std::sqrt(squares / n + 1e-5);
    for (int64_t j = 0; j < n; ++j) {
      const size_t i = static_cast<size_t>(r * n + j);
      const double sc = std::fabs(scale[scalar_scale ? 0 : static_cast<size_t>(j)]);
      const double b = bias_kind == 0 ? 0.0 : std::fabs(bias[bias_kind == 2 ? 0 : static_cast<size_t>(j)]);
      tol_y[i] =
          u * ((n + 4) * mean_abs * inv * sc + (n + 8) * (std::fabs(y[i]) + b) + 4 * std::fabs(y[i]) + 4 * b) + 1e-30;
    }
    tol_mean[static_cast<size_t>(r)] = u * ((n + 4) * mean_abs + std::fabs(mean)) + 1e-30;
    tol_inv[static_cast<size_t>(r)] = (n + 8) * u * inv;
  }
  expect_within(c, "layer_norm_f32_simd", tol_y, outputs, 0);
  if (outputs == 3) {
    expect_within(c, "layer_norm_f32_simd", tol_mean, outputs, 1);
    expect_within(c, "layer_norm_f32_simd", tol_inv, outputs, 2);
  }
}

TEST(NormOptimized, LayerNormRandomShapes) {
  std::mt19937 rng(31);
  const int64_t sizes[] = {1, 3, 7, 13, 17, 33, 64, 100, 512};
  for (int t = 0; t < 30; ++t) {
    const int64_t n = sizes[t % 9];
    const int64_t rows = std::uniform_int_distribution<int64_t>(1, 9)(rng);
    const bool two_axes = t % 4 == 3;
    graph::Shape shape = two_axes ? graph::Shape{rows, 3, n} : graph::Shape{2, rows, n};
    check_layer_norm(rng, shape, two_axes ? -2 : -1, t % 5 == 1, t % 3, t % 2 ? 3 : 1);
  }
  check_layer_norm(rng, {50, 1, 512}, -1, false, 1, 1);  // the policy decoder's
  check_layer_norm(rng, {241, 1, 512}, -1, false, 1, 3);  // the encoder's: enough rows for 2 threads
}

TEST(NormOptimized, LayerNormDeclinesPartialBroadcast) {
  std::mt19937 rng(33);
  NodeCase c{"LayerNormalization"};
  c.input(random_tensor(rng, {2, 3, 4})).input(random_tensor(rng, {4})).attr("axis", int64_t{1});
  EXPECT_EQ(chosen_kernel(c), "ref");
}

TEST(NormOptimized, SoftmaxRandomShapes) {
  std::mt19937 rng(35);
  for (int64_t n : {1, 3, 7, 13, 17, 33, 64, 241, 1000}) {
    // The last: the policy's attention scores, enough rows for 2 threads.
    for (const graph::Shape& shape : {graph::Shape{n}, graph::Shape{3, 5, n}, graph::Shape{8, 50, n}}) {
      SCOPED_TRACE("Softmax X " + graph::to_string(shape));
      NodeCase c{"Softmax"};
      c.input(random_tensor(rng, shape, -10.0f, 10.0f));
      const std::vector<float> y = reference_output(c);
      std::vector<double> tol(y.size());
      for (size_t i = 0; i < y.size(); ++i) tol[i] = y[i] * (6e-7 + (n + 8) * kUnitRoundoff) + 1e-30;
      expect_within(c, "softmax_f32_simd", tol);
    }
  }
}

TEST(NormOptimized, SoftmaxDeclinesInnerAxes) {
  std::mt19937 rng(37);
  NodeCase c{"Softmax"};
  c.input(random_tensor(rng, {3, 4, 5})).attr("axis", int64_t{1});
  EXPECT_EQ(chosen_kernel(c), "ref");
}

TEST(NormOptimized, BatchNormRandomShapes) {
  std::mt19937 rng(39);
  for (const graph::Shape& shape :
       std::vector<graph::Shape>{{1, 3, 7, 13}, {2, 17, 5, 3}, {1, 64, 56, 56}, {3, 5}, {2, 4, 33}}) {
    SCOPED_TRACE("BatchNorm X " + graph::to_string(shape));
    const int64_t channels = shape[1];
    const std::vector<float> x = random_floats(rng, graph::numel(shape), -3.0f, 3.0f);
    const std::vector<float> scale = random_floats(rng, channels, -2.0f, 2.0f);
    const std::vector<float> bias = random_floats(rng, channels);
    const std::vector<float> mean = random_floats(rng, channels);
    const std::vector<float> var = random_floats(rng, channels, 0.1f, 2.0f);
    NodeCase c{"BatchNormalization"};
    c.input(Tensor::f32(shape, x))
        .constant(Tensor::f32({channels}, scale))
        .constant(Tensor::f32({channels}, bias))
        .constant(Tensor::f32({channels}, mean))
        .constant(Tensor::f32({channels}, var));
    const std::vector<float> y = reference_output(c);
    const int64_t plane = graph::numel(shape) / (shape[0] * channels);
    std::vector<double> tol(y.size());
    for (size_t i = 0; i < y.size(); ++i) {
      const size_t ch = static_cast<size_t>(static_cast<int64_t>(i) / plane % channels);
      const double gain = scale[ch] / std::sqrt(var[ch] + 1e-5);
      tol[i] = kUnitRoundoff * (4 * std::fabs((x[i] - mean[ch]) * gain) + 2 * std::fabs(y[i])) + 1e-30;
    }
    expect_within(c, "batch_norm_f32_simd", tol);
  }
}

}  // namespace
}  // namespace omni::testing
