// The Winograd F(4x4, 3x3) Conv / FusedConv kernels against the reference kernels, on every
// ISA of this CPU. The kernels are called directly (found in the registry by name), so every
// shape is tested whether or not the selection rule would pick Winograd for it; a separate
// test checks the selection itself through the session.
//
// Tolerance. Winograd's transforms amplify rounding (B's entries reach 5, A's 8) by a
// constant factor; relative to S = sum |w| |x| + |b| + |r| (the reference run on absolute
// values, no activation) the error does not grow with C on random data. With u = 2^-24:
//   |winograd - reference| <= (128 + C) u S
// Measured (this test, AVX2 and AVX-512): at most ~50 u S for C = 1 ... 300; the C term
// leaves room for the slow growth of worst cases with the sum's length.
// Determinism: 1, 2, 3 and 4 threads, and two runs of one prepared kernel, agree bitwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>

#include "omni/kernels/registry.h"
#include "optimized_test_util.h"

namespace omni::testing {
namespace {

struct WinoCase {
  int64_t n = 1, c = 3, h = 9, w = 9, m = 8;
  int64_t pad_top = 1, pad_left = 1, pad_bottom = 1, pad_right = 1;
  bool bias = true, residual = false, relu = false;
  std::string label() const {
    return "N" + std::to_string(n) + " C" + std::to_string(c) + " " + std::to_string(h) + "x" + std::to_string(w) +
           " M" + std::to_string(m) + " pads " + std::to_string(pad_top) + std::to_string(pad_left) +
           std::to_string(pad_bottom) + std::to_string(pad_right) + (bias ? " bias" : "") +
           (residual ? " residual" : "") + (relu ? " relu" : "");
  }
};

NodeCase make_case(const WinoCase& p, uint32_t seed, int64_t stride = 1, int64_t dilation = 1) {
  const bool fused = p.residual || p.relu;
  NodeCase c{.op = fused ? "FusedConv" : "Conv"};
  c.input(Tensor::f32({p.n, p.c, p.h, p.w}, random_floats(static_cast<size_t>(p.n * p.c * p.h * p.w), seed)));
  c.constant(Tensor::f32({p.m, p.c, 3, 3}, random_floats(static_cast<size_t>(p.m * p.c * 9), seed + 1)));
  c.attr("strides", std::vector<int64_t>{stride, stride}).attr("dilations", std::vector<int64_t>{dilation, dilation});
  c.attr("pads", std::vector<int64_t>{p.pad_top, p.pad_left, p.pad_bottom, p.pad_right});
  if (p.bias) {
    c.constant(Tensor::f32({p.m}, random_floats(static_cast<size_t>(p.m), seed + 2)));
  } else if (p.residual) {
    c.no_input();
  }
  if (p.residual) {
    const int64_t oh = p.h + p.pad_top + p.pad_bottom - 2, ow = p.w + p.pad_left + p.pad_right - 2;
    c.input(Tensor::f32({p.n, p.m, oh, ow}, random_floats(static_cast<size_t>(p.n * p.m * oh * ow), seed + 3)));
  }
  if (fused) c.attr("activation", std::string(p.relu ? "Relu" : ""));
  return c;
}

std::string winograd_name(const NodeCase& c, Isa isa) {
  const std::string prefix = c.op == "Conv" ? "conv" : "fused_conv";
  return prefix + "_f32_winograd_f43_" + std::string(kernels::isa_name(isa));
}

const kernels::Kernel* find_kernel(const std::string& op, const std::string& name) {
  for (const kernels::Kernel* k : kernels::KernelRegistry::global().kernels_for(op)) {
    if (k->name == name) return k;
  }
  return nullptr;
}

// Runs `kernel` on the case's inputs directly: prepare once, then run with `threads` threads
// into an output poisoned with NaN, twice (the two runs must agree bitwise).
std::vector<float> run_direct(const kernels::Kernel& kernel, const NodeCase& c, int threads) {
  const graph::Graph g = c.make().build();
  const graph::Node& node = g.nodes.at(0);
  const kernels::PrepareContext pctx(g, node);
  const std::unique_ptr<kernels::KernelState> state = kernel.prepare(pctx);
  std::vector<std::vector<float>> input_data;
  std::vector<kernels::TensorRef> inputs;
  for (size_t i = 0; i < c.inputs.size(); ++i) {
    input_data.push_back(c.inputs[i].tensor ? c.inputs[i].tensor->values<float>() : std::vector<float>{});
  }
  for (size_t i = 0; i < c.inputs.size(); ++i) {
    kernels::TensorRef ref;
    if (c.inputs[i].tensor) {
      ref.shape = c.inputs[i].tensor->shape;
      ref.numel = static_cast<int64_t>(input_data[i].size());
      ref.data = input_data[i].data();
    }
    inputs.push_back(ref);
  }
  const graph::Value& out_value = g.value(node.outputs.at(0));
  std::vector<float> out(static_cast<size_t>(graph::numel(out_value.shape)));
  kernels::TensorRef out_ref{DType::kFloat32, out_value.shape, out.data(), static_cast<int64_t>(out.size())};
  const size_t scratch_bytes = (state->scratch_bytes + 63) / 64 * 64 + 64;
  void* scratch = std::aligned_alloc(64, scratch_bytes);
  std::vector<float> first;
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::fill(out.begin(), out.end(), std::nanf(""));
    // Stale scratch must not matter either.
    std::memset(scratch, attempt == 0 ? 0xff : 0x00, scratch_bytes);
    const kernels::RunContext rctx{inputs, std::span<const kernels::TensorRef>(&out_ref, 1), state.get(), scratch,
                                   threads};
    kernel.run(rctx);
    if (attempt == 0) first = out;
  }
  std::free(scratch);
  EXPECT_EQ(std::memcmp(first.data(), out.data(), out.size() * sizeof(float)), 0) << "two runs differ";
  return out;
}

double worst_ratio = 0.0;  // largest |error| / (u S) seen, for calibrating the bound

void expect_case(const WinoCase& p, uint32_t seed) {
  SCOPED_TRACE(p.label());
  const NodeCase c = make_case(p, seed);
  const std::vector<float> expected = c.make().run()[0].values<float>();
  const std::vector<float> magnitude = c.make(true).run()[0].values<float>();
  const double u = std::ldexp(1.0, -24);
  const double factor = (128.0 + static_cast<double>(p.c)) * u;
  for (Isa isa : optimized_isas()) {
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    const kernels::Kernel* kernel = find_kernel(c.op, winograd_name(c, isa));
    ASSERT_NE(kernel, nullptr) << winograd_name(c, isa) << " not registered";
    const std::vector<float> one = run_direct(*kernel, c, 1);
    ASSERT_EQ(one.size(), expected.size());
    for (int threads = 2; threads <= kMaxTestThreads; ++threads) {
      const std::vector<float> many = run_direct(*kernel, c, threads);
      EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(float)), 0)
          << "1 and " << threads << " threads differ";
    }
    size_t bad = 0;
    for (size_t i = 0; i < one.size(); ++i) {
      const double err = std::fabs(static_cast<double>(one[i]) - expected[i]);
      if (magnitude[i] > 0) worst_ratio = std::max(worst_ratio, err / (u * magnitude[i]));
      if (!(err <= factor * magnitude[i] + 1e-30) && ++bad <= 3) {
        ADD_FAILURE() << "at " << i << ": " << one[i] << " vs reference " << expected[i] << " (tolerance "
                      << factor * magnitude[i] << ")";
      }
    }
    EXPECT_EQ(bad, 0u) << "elements outside the tolerance";
  }
}

TEST(ConvWinograd, OddSizesChannelsAndPadding) {
  uint32_t seed = 1;
  for (int64_t h : {1, 3, 5, 7, 13})
    for (int64_t w : {1, 3, 5, 7, 13})
      for (int64_t pad : {0, 1}) {
        if (pad == 0 && (h < 3 || w < 3)) continue;
        expect_case({.c = 3, .h = h, .w = w, .m = 5, .pad_top = pad, .pad_left = pad, .pad_bottom = pad,
                     .pad_right = pad},
                    seed++);
      }
  for (int64_t c : {1, 3, 17})
    for (int64_t m : {1, 3, 17}) expect_case({.c = c, .h = 7, .w = 13, .m = m}, seed++);
}

TEST(ConvWinograd, EpilogueAndBatch) {
  uint32_t seed = 100;
  for (bool bias : {false, true})
    for (bool residual : {false, true})
      for (bool relu : {false, true}) {
        expect_case({.n = 2, .c = 17, .h = 13, .w = 7, .m = 17, .bias = bias, .residual = residual, .relu = relu},
                    seed++);
      }
  // Asymmetric padding (and windows reaching only one border).
  expect_case({.n = 2, .c = 5, .h = 11, .w = 10, .m = 7, .pad_top = 0, .pad_left = 2, .pad_bottom = 1, .pad_right = 0,
               .residual = true, .relu = true},
              seed++);
}

TEST(ConvWinograd, BlocksChunksAndChannelBlocks) {
  // Several tile blocks and filter chunks (C = 32, M = 40, 60 x 60, batch 2), several K blocks of
  // the GEMM (C = 600, past every micro-kernel's kc), a ResNet layer-4-like shape (on AVX-512:
  // the 16-wide AVX2 GEMM).
  expect_case({.n = 2, .c = 32, .h = 60, .w = 60, .m = 40, .residual = true, .relu = true}, 200);
  expect_case({.c = 600, .h = 6, .w = 9, .m = 20}, 201);
  expect_case({.c = 128, .h = 7, .w = 7, .m = 130, .relu = true}, 202);
  // 49 tiles: a partial last panel of the 32-wide AVX-512 micro-kernels.
  expect_case({.c = 20, .h = 25, .w = 25, .m = 27, .bias = false, .residual = true}, 203);
}

TEST(ConvWinograd, RandomizedShapes) {
  std::mt19937 rng(7);
  auto pick = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  for (int i = 0; i < 25; ++i) {
    WinoCase p;
    p.n = pick(1, 2);
    p.c = pick(1, 40);
    p.m = pick(1, 40);
    p.pad_top = pick(0, 2), p.pad_left = pick(0, 2), p.pad_bottom = pick(0, 2), p.pad_right = pick(0, 2);
    p.h = pick(std::max<int64_t>(1, 3 - p.pad_top - p.pad_bottom), 24);
    p.w = pick(std::max<int64_t>(1, 3 - p.pad_left - p.pad_right), 24);
    p.bias = pick(0, 1), p.residual = pick(0, 1), p.relu = pick(0, 1);
    expect_case(p, 1000 + static_cast<uint32_t>(i) * 10);
  }
  std::printf("worst |error| / (u S) over all cases: %.1f\n", worst_ratio);
}

TEST(ConvWinograd, SelectionThroughTheSession) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    // A ResNet18 layer-1 3x3 (56 x 56 x 64) goes to Winograd ...
    const NodeCase resnet = make_case({.c = 64, .h = 56, .w = 56, .m = 64, .relu = true}, 1);
    EXPECT_EQ(chosen_kernel(resnet), winograd_name(resnet, isa));
    // ... and so does the policy's 15x20x256 (20 tiles); 7x7x512 (4 tiles), tiny convs,
    // strided and dilated ones stay with im2col.
    const NodeCase policy = make_case({.c = 256, .h = 15, .w = 20, .m = 256}, 5);
    EXPECT_EQ(chosen_kernel(policy), winograd_name(policy, isa));
    EXPECT_NE(chosen_kernel(make_case({.c = 512, .h = 7, .w = 7, .m = 512}, 6)).find("im2col"), std::string::npos);
    EXPECT_NE(chosen_kernel(make_case({.c = 3, .h = 5, .w = 5, .m = 4}, 2)).find("im2col"), std::string::npos);
    EXPECT_NE(chosen_kernel(make_case({.c = 64, .h = 56, .w = 56, .m = 64}, 3, 2)).find("im2col"), std::string::npos);
    EXPECT_NE(chosen_kernel(make_case({.c = 64, .h = 56, .w = 56, .m = 64, .pad_top = 2, .pad_left = 2,
                                       .pad_bottom = 2, .pad_right = 2},
                                      4, 1, 2))
                  .find("im2col"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace omni::testing
