// The SIMD pooling kernels (kernels/simd/pool.cpp) against the reference, on every ISA of
// this CPU, on random geometries (odd sizes, tails, padding, strides 1/2/3, dilations,
// ceil_mode) and the ResNet18 stem's MaxPool. Tolerance: MaxPool and GlobalMaxPool are exact
// (a max rounds nothing); the average pools sum K taps in float where the reference sums in
// double, within expect_matches_reference's (2K + 8) u S with K the window's taps.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "nn_optimized_test_util.h"

namespace omni::testing {
namespace {

constexpr const char* kVariant = "pool_f32_simd";

struct Window {
  int64_t kernel, stride, dilation, pad_begin, pad_end;
};

NodeCase window_pool(const std::string& op, const Tensor& x, const std::vector<Window>& axes, bool ceil_mode,
                     bool count_include_pad) {
  std::vector<int64_t> kernel, strides, dilations, pads_begin, pads_end;
  for (const Window& w : axes) {
    kernel.push_back(w.kernel);
    strides.push_back(w.stride);
    dilations.push_back(w.dilation);
    pads_begin.push_back(w.pad_begin);
    pads_end.push_back(w.pad_end);
  }
  std::vector<int64_t> pads = pads_begin;
  pads.insert(pads.end(), pads_end.begin(), pads_end.end());
  NodeCase c{op};
  c.input(x)
      .attr("kernel_shape", kernel)
      .attr("strides", strides)
      .attr("pads", pads)
      .attr("ceil_mode", int64_t{ceil_mode});
  if (op == "MaxPool") c.attr("dilations", dilations);
  if (op == "AveragePool") c.attr("count_include_pad", int64_t{count_include_pad});
  return c;
}

TEST(PoolOptimized, RandomWindowPools) {
  std::mt19937 rng(5);
  const int64_t sizes[] = {1, 3, 7, 13, 17, 33, 40, 57};
  auto pick = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  int cases = 0;
  while (cases < 60) {
    const bool two_d = pick(0, 3) != 0;
    const std::string op = pick(0, 1) ? "MaxPool" : "AveragePool";
    std::vector<int64_t> spatial;
    std::vector<Window> axes;
    for (int a = 0; a < (two_d ? 2 : 1); ++a) {
      Window w{pick(1, 4), pick(1, 3), op == "MaxPool" ? pick(1, 2) : 1, 0, 0};
      w.pad_begin = pick(0, std::min<int64_t>(w.kernel - 1, 2));
      w.pad_end = pick(0, std::min<int64_t>(w.kernel - 1, 2));
      const int64_t in = sizes[pick(0, 7)];
      if (in + w.pad_begin + w.pad_end < (w.kernel - 1) * w.dilation + 1) continue;
      spatial.push_back(in);
      axes.push_back(w);
    }
    if (axes.size() != (two_d ? 2u : 1u)) continue;
    graph::Shape shape = {pick(1, 2), pick(1, 5)};
    shape.insert(shape.end(), spatial.begin(), spatial.end());
    const NodeCase c = window_pool(op, random_tensor(rng, shape), axes, pick(0, 1) == 1, pick(0, 1) == 1);
    int64_t taps = 1;
    for (const Window& w : axes) taps *= w.kernel;
    SCOPED_TRACE(op + " X " + graph::to_string(shape) + " kernel " + std::to_string(axes.back().kernel) + " stride " +
                 std::to_string(axes.back().stride));
    expect_matches_reference(c, taps, kVariant);
    ++cases;
  }
}

TEST(PoolOptimized, ResNet18StemMaxPool) {
  std::mt19937 rng(7);
  const NodeCase c =
      window_pool("MaxPool", random_tensor(rng, {1, 8, 112, 112}), {{3, 2, 1, 1, 1}, {3, 2, 1, 1, 1}}, false, false);
  expect_matches_reference(c, 9, kVariant);
}

TEST(PoolOptimized, GlobalPools) {
  std::mt19937 rng(9);
  for (const graph::Shape& shape : std::vector<graph::Shape>{
           {1, 1, 1, 1}, {1, 3, 7, 7}, {2, 5, 13, 17}, {1, 4, 33}, {1, 2, 40, 33}, {1, 16, 2, 3, 5}}) {
    SCOPED_TRACE(graph::to_string(shape));
    const Tensor x = random_tensor(rng, shape);
    const int64_t plane = graph::numel(shape) / (shape[0] * shape[1]);
    expect_matches_reference(NodeCase{"GlobalAveragePool"}.input(x), plane, kVariant);
    expect_matches_reference(NodeCase{"GlobalMaxPool"}.input(x), plane, kVariant);
  }
}

// A NaN in a window makes its max NaN, in the vector columns and at the edges.
TEST(PoolOptimized, MaxPropagatesNaN) {
  std::mt19937 rng(11);
  std::vector<float> v = random_floats(rng, 2 * 40 * 40);
  for (size_t i : {0u, 77u, 1000u, 1599u, 2000u}) v[i] = std::numeric_limits<float>::quiet_NaN();
  const Tensor x = Tensor::f32({1, 2, 40, 40}, v);
  NodeCase window = window_pool("MaxPool", x, {{3, 1, 1, 1, 1}, {3, 1, 1, 1, 1}}, false, false);
  expect_within(window, kVariant, std::vector<double>(2 * 40 * 40, 0.0));
  NodeCase strided = window_pool("MaxPool", x, {{2, 2, 1, 0, 0}, {2, 2, 1, 0, 0}}, false, false);
  expect_within(strided, kVariant, std::vector<double>(2 * 20 * 20, 0.0));
  expect_within(NodeCase{"GlobalMaxPool"}.input(x), kVariant, std::vector<double>(2, 0.0));
}

// What the SIMD kernels decline goes to the reference: Indices, 3-D windows, int8.
TEST(PoolOptimized, DeclinesWhatItDoesNotHandle) {
  std::mt19937 rng(13);
  const NodeCase with_indices =
      window_pool("MaxPool", random_tensor(rng, {1, 2, 9, 9}), {{2, 2, 1, 0, 0}, {2, 2, 1, 0, 0}}, false, false);
  EXPECT_EQ(Session::from_graph(with_indices.make().build(2), fastest(1)).steps().at(0).kernel, "ref");
  const NodeCase three_d = window_pool("MaxPool", random_tensor(rng, {1, 2, 4, 4, 4}),
                                       {{2, 1, 1, 0, 0}, {2, 1, 1, 0, 0}, {2, 1, 1, 0, 0}}, false, false);
  EXPECT_EQ(chosen_kernel(three_d), "ref");
  NodeCase int8{"MaxPool"};
  int8.input(Tensor::of<int8_t>({1, 1, 4, 4}, std::vector<int8_t>(16, 3)))
      .attr("kernel_shape", std::vector<int64_t>{2, 2});
  EXPECT_EQ(chosen_kernel(int8), "ref");
}

}  // namespace
}  // namespace omni::testing
