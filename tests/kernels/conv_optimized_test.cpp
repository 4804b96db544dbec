// The packed-GEMM Conv and FusedConv kernels (1x1 and im2col) against the reference kernels
// on every ISA of this CPU: ResNet18's layer kinds at small sizes, odd channel counts and
// spatial tails, stride / pad / dilation variants, 1-D convs, batches, bias, residual and
// ReLU, plus randomized shapes; their bf16 forms (Precision::kBf16) on the layer kinds, pixel
// rows, odd K and random shapes; their int8 forms (Precision::kInt8: bitwise the int8 reference
// Conv) on the same; and the cases that must stay with the reference. Tolerance and determinism
// checks: optimized_test_util.h.
#include <gtest/gtest.h>

#include <random>

#include "optimized_test_util.h"

namespace omni::testing {
namespace {

struct ConvCase {
  int64_t n = 1, c = 3, h = 9, w = 9, m = 8, kh = 3, kw = 3;
  int64_t stride_h = 1, stride_w = 1, dil_h = 1, dil_w = 1;
  int64_t pad_top = 1, pad_left = 1, pad_bottom = 1, pad_right = 1;
  bool bias = true, residual = false, relu = false, one_d = false;
  std::string auto_pad;  // empty: explicit pads
};

int64_t out_dim(int64_t in, int64_t kernel, int64_t stride, int64_t dil, int64_t pad) {
  return (in + pad - ((kernel - 1) * dil + 1)) / stride + 1;
}

NodeCase make_case(const ConvCase& p, uint32_t seed) {
  const bool fused = p.residual || p.relu;
  NodeCase c{.op = fused ? "FusedConv" : "Conv"};
  const int64_t h = p.one_d ? 1 : p.h, kh = p.one_d ? 1 : p.kh;
  const size_t x_size = static_cast<size_t>(p.n * p.c * h * p.w);
  const size_t w_size = static_cast<size_t>(p.m * p.c * kh * p.kw);
  if (p.one_d) {
    c.input(Tensor::f32({p.n, p.c, p.w}, random_floats(x_size, seed)));
    c.constant(Tensor::f32({p.m, p.c, p.kw}, random_floats(w_size, seed + 1)));
    c.attr("strides", std::vector<int64_t>{p.stride_w}).attr("dilations", std::vector<int64_t>{p.dil_w});
    c.attr("pads", std::vector<int64_t>{p.pad_left, p.pad_right});
  } else {
    c.input(Tensor::f32({p.n, p.c, p.h, p.w}, random_floats(x_size, seed)));
    c.constant(Tensor::f32({p.m, p.c, p.kh, p.kw}, random_floats(w_size, seed + 1)));
    c.attr("strides", std::vector<int64_t>{p.stride_h, p.stride_w});
    c.attr("dilations", std::vector<int64_t>{p.dil_h, p.dil_w});
    if (p.auto_pad.empty()) {
      c.attr("pads", std::vector<int64_t>{p.pad_top, p.pad_left, p.pad_bottom, p.pad_right});
    } else {
      c.attr("auto_pad", p.auto_pad);
    }
  }
  if (p.bias) {
    c.constant(Tensor::f32({p.m}, random_floats(static_cast<size_t>(p.m), seed + 2)));
  } else if (p.residual) {
    c.no_input();
  }
  if (p.residual) {
    Shape y = {p.n, p.m};
    if (!p.one_d) y.push_back(out_dim(p.h, p.kh, p.stride_h, p.dil_h, p.pad_top + p.pad_bottom));
    y.push_back(out_dim(p.w, p.kw, p.stride_w, p.dil_w, p.pad_left + p.pad_right));
    c.input(Tensor::f32(y, random_floats(static_cast<size_t>(graph::numel(y)), seed + 3)));
  }
  if (fused) c.attr("activation", std::string(p.relu ? "Relu" : ""));
  return c;
}

bool is_1x1(const ConvCase& p) {
  const bool unpadded = p.pad_top == 0 && p.pad_left == 0 && p.pad_bottom == 0 && p.pad_right == 0;
  return p.kh == 1 && p.kw == 1 && p.stride_h == 1 && p.stride_w == 1 && unpadded;
}

void expect_case(const ConvCase& p, uint32_t seed, kernels::Precision precision = kernels::Precision::kFloat32) {
  SCOPED_TRACE(std::string(kernels::precision_name(precision)) + " N" + std::to_string(p.n) + " C" +
               std::to_string(p.c) + " " + std::to_string(p.h) + "x" + std::to_string(p.w) + " M" +
               std::to_string(p.m) + " k" + std::to_string(p.kh) + "x" + std::to_string(p.kw) + " s" +
               std::to_string(p.stride_h) + "," + std::to_string(p.stride_w) + " d" + std::to_string(p.dil_h) + "," +
               std::to_string(p.dil_w) + (p.bias ? " bias" : "") + (p.residual ? " residual" : "") +
               (p.relu ? " relu" : "") + (p.one_d ? " 1-D" : ""));
  const int64_t k = p.c * (p.one_d ? 1 : p.kh) * p.kw;
  const std::string dtype = precision == kernels::Precision::kBf16 ? "bf16_" : "f32_";
  expect_matches_reference(make_case(p, seed), k, dtype + (is_1x1(p) && !p.one_d ? "1x1" : "im2col"), precision);
}

ConvCase random_case(std::mt19937& rng) {
  auto pick = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  ConvCase p;
  p.n = pick(1, 2);
  p.c = pick(1, 20);
  p.m = pick(1, 40);
  p.kh = pick(1, 4);
  p.kw = pick(1, 4);
  p.stride_h = pick(1, 3);
  p.stride_w = pick(1, 3);
  p.dil_h = pick(1, 2);
  p.dil_w = pick(1, 2);
  p.pad_top = pick(0, 2);
  p.pad_left = pick(0, 2);
  p.pad_bottom = pick(0, 2);
  p.pad_right = pick(0, 2);
  p.h = pick((p.kh - 1) * p.dil_h + 1, 20);
  p.w = pick((p.kw - 1) * p.dil_w + 1, 20);
  p.bias = pick(0, 1);
  p.residual = pick(0, 1);
  p.relu = pick(0, 1);
  return p;
}

TEST(ConvOptimized, ResNetLayerKinds) {
  // The stem 7x7/2 pad 3, 3x3/1, 3x3/2, 1x1/1 and 1x1/2 (downsample), at small sizes.
  expect_case({.c = 3, .h = 32, .w = 32, .m = 16, .kh = 7, .kw = 7, .stride_h = 2, .stride_w = 2, .pad_top = 3,
               .pad_left = 3, .pad_bottom = 3, .pad_right = 3, .relu = true},
              1);
  expect_case({.c = 16, .h = 14, .w = 14, .m = 16, .relu = true}, 2);
  expect_case({.c = 64, .h = 6, .w = 6, .m = 16, .residual = true}, 7);  // K = 576: several K blocks
  expect_case({.c = 16, .h = 14, .w = 14, .m = 16, .residual = true, .relu = true}, 3);
  expect_case({.c = 16, .h = 14, .w = 14, .m = 32, .stride_h = 2, .stride_w = 2, .relu = true}, 4);
  expect_case({.c = 16, .h = 14, .w = 14, .m = 32, .kh = 1, .kw = 1, .stride_h = 2, .stride_w = 2, .pad_top = 0,
               .pad_left = 0, .pad_bottom = 0, .pad_right = 0},
              5);
  expect_case({.c = 32, .h = 7, .w = 7, .m = 24, .kh = 1, .kw = 1, .pad_top = 0, .pad_left = 0, .pad_bottom = 0,
               .pad_right = 0, .residual = true, .relu = true},
              6);
}

TEST(ConvOptimized, SmallMapsWithManyFiltersRunAsPixelRows) {
  // Few pixels, many filters: the transposed GEMM (pixel rows, conv.cpp), with its bias,
  // residual, ReLU, strides, several K blocks, batches and pixel counts that fill no panel.
  expect_case({.c = 64, .h = 7, .w = 7, .m = 64, .residual = true, .relu = true}, 31);
  expect_case({.c = 48, .h = 6, .w = 6, .m = 128, .bias = false, .relu = true}, 32);
  expect_case({.n = 2, .c = 64, .h = 14, .w = 14, .m = 64, .stride_h = 2, .stride_w = 2, .residual = true}, 33);
  expect_case({.c = 64, .h = 3, .w = 9, .m = 72, .relu = true}, 34);
  expect_case({.c = 300, .h = 13, .w = 13, .m = 48, .kh = 1, .kw = 1, .stride_h = 2, .stride_w = 2, .pad_top = 0,
               .pad_left = 0, .pad_bottom = 0, .pad_right = 0},
              35);
}

TEST(ConvOptimized, OddChannelsAndSpatialTails) {
  uint32_t seed = 100;
  for (int64_t m : {1, 7, 13, 17, 33})
    for (int64_t c : {1, 3, 13}) expect_case({.c = c, .h = 5, .w = 11, .m = m}, seed++);
  for (int64_t hw : {1, 2, 3, 17}) expect_case({.c = 4, .h = hw, .w = hw, .m = 5}, seed++);
  expect_case({.c = 5, .h = 1, .w = 1, .m = 65, .kh = 1, .kw = 1, .pad_top = 0, .pad_left = 0, .pad_bottom = 0,
               .pad_right = 0, .bias = false},
              seed++);
}

TEST(ConvOptimized, StridePadDilationVariants) {
  uint32_t seed = 200;
  expect_case({.c = 3, .h = 13, .w = 10, .m = 9, .stride_h = 2, .stride_w = 3}, seed++);
  expect_case({.c = 3, .h = 13, .w = 10, .m = 9, .dil_h = 2, .dil_w = 3}, seed++);
  expect_case({.c = 3, .h = 12, .w = 12, .m = 9, .pad_top = 0, .pad_left = 2, .pad_bottom = 3, .pad_right = 1},
              seed++);
  expect_case({.c = 2, .h = 6, .w = 6, .m = 4, .kh = 5, .kw = 5, .pad_top = 4, .pad_left = 4, .pad_bottom = 4,
               .pad_right = 4},
              seed++);  // windows wholly in the padding
  expect_case({.c = 3, .h = 9, .w = 8, .m = 6, .kh = 2, .kw = 3, .stride_h = 2, .auto_pad = "SAME_UPPER"}, seed++);
  expect_case({.c = 3, .h = 9, .w = 8, .m = 6, .kh = 2, .kw = 4, .auto_pad = "SAME_LOWER"}, seed++);
  expect_case({.c = 3, .h = 9, .w = 8, .m = 6, .auto_pad = "VALID"}, seed++);
  expect_case({.n = 3, .c = 5, .h = 6, .w = 7, .m = 11, .residual = true, .relu = true}, seed++);
  expect_case({.n = 2, .c = 8, .h = 5, .w = 5, .m = 8, .kh = 1, .kw = 1, .pad_top = 0, .pad_left = 0,
               .pad_bottom = 0, .pad_right = 0, .residual = true},
              seed++);
}

TEST(ConvOptimized, OneDimensional) {
  expect_case({.c = 4, .w = 19, .m = 7, .kh = 1, .kw = 3, .one_d = true}, 300);
  expect_case({.n = 2, .c = 3, .w = 16, .m = 5, .kh = 1, .kw = 5, .stride_w = 2, .dil_w = 2, .pad_left = 2,
               .pad_right = 0, .relu = true, .one_d = true},
              301);
}

TEST(ConvOptimized, RandomizedShapes) {
  std::mt19937 rng(42);
  for (int i = 0; i < 40; ++i) expect_case(random_case(rng), 1000 + static_cast<uint32_t>(i) * 10);
}

TEST(ConvOptimized, Bf16) {
#if !defined(__x86_64__)
  GTEST_SKIP() << "bf16 kernels are x86's; elsewhere a bf16 session runs float32 (Session tests)";
#endif
  const auto bf16 = kernels::Precision::kBf16;
  // The stem (K = 147, odd: the last pair's second half is padding), 3x3/2, several K blocks,
  // 1x1 with a residual, 1x1/2, pixel rows, and an odd K of 27; at 64 filters or more (fewer
  // stay float32: the test below).
  expect_case({.c = 3, .h = 32, .w = 32, .m = 64, .kh = 7, .kw = 7, .stride_h = 2, .stride_w = 2, .pad_top = 3,
               .pad_left = 3, .pad_bottom = 3, .pad_right = 3, .relu = true},
              1, bf16);
  expect_case({.c = 16, .h = 14, .w = 14, .m = 67, .stride_h = 2, .stride_w = 2, .relu = true}, 4, bf16);
  expect_case({.c = 64, .h = 6, .w = 6, .m = 70, .residual = true}, 7, bf16);
  expect_case({.c = 32, .h = 7, .w = 7, .m = 88, .kh = 1, .kw = 1, .pad_top = 0, .pad_left = 0, .pad_bottom = 0,
               .pad_right = 0, .residual = true, .relu = true},
              6, bf16);
  expect_case({.c = 16, .h = 14, .w = 14, .m = 96, .kh = 1, .kw = 1, .stride_h = 2, .stride_w = 2, .pad_top = 0,
               .pad_left = 0, .pad_bottom = 0, .pad_right = 0},
              5, bf16);
  expect_case({.c = 64, .h = 7, .w = 7, .m = 64, .residual = true, .relu = true}, 31, bf16);
  expect_case({.n = 2, .c = 64, .h = 14, .w = 14, .m = 64, .stride_h = 2, .stride_w = 2, .residual = true}, 33, bf16);
  expect_case({.c = 3, .h = 5, .w = 11, .m = 77}, 8, bf16);
  std::mt19937 rng(43);
  for (int i = 0; i < 20; ++i) {
    ConvCase c = random_case(rng);
    c.m += 63;  // 64 ... 103 filters
    expect_case(c, 2000 + static_cast<uint32_t>(i) * 10, bf16);
  }
}

void expect_int8_case(const ConvCase& p, uint32_t seed) {
  SCOPED_TRACE("int8 N" + std::to_string(p.n) + " C" + std::to_string(p.c) + " " + std::to_string(p.h) + "x" +
               std::to_string(p.w) + " M" + std::to_string(p.m) + " k" + std::to_string(p.kh) + "x" +
               std::to_string(p.kw) + " s" + std::to_string(p.stride_h) + "," + std::to_string(p.stride_w) + " d" +
               std::to_string(p.dil_h) + "," + std::to_string(p.dil_w) + (p.bias ? " bias" : "") +
               (p.residual ? " residual" : "") + (p.relu ? " relu" : "") + (p.one_d ? " 1-D" : ""));
  expect_int8_matches_reference(with_input_scale(make_case(p, seed)), is_1x1(p) && !p.one_d ? "1x1" : "im2col");
}

TEST(ConvOptimized, Int8EqualsTheInt8ReferenceBitwise) {
  // As the bf16 cases: the stem (K = 147, not a multiple of 4: the last quad is padding),
  // 3x3/2, several K blocks, 1x1 with a residual, 1x1/2, a batch, 1-D, and random shapes.
  expect_int8_case({.c = 3, .h = 32, .w = 32, .m = 64, .kh = 7, .kw = 7, .stride_h = 2, .stride_w = 2, .pad_top = 3,
                    .pad_left = 3, .pad_bottom = 3, .pad_right = 3, .relu = true},
                   1);
  expect_int8_case({.c = 16, .h = 14, .w = 14, .m = 67, .stride_h = 2, .stride_w = 2, .relu = true}, 4);
  expect_int8_case({.c = 250, .h = 6, .w = 6, .m = 70, .residual = true}, 7);  // K = 2250: two K blocks
  expect_int8_case({.c = 32, .h = 7, .w = 7, .m = 88, .kh = 1, .kw = 1, .pad_top = 0, .pad_left = 0, .pad_bottom = 0,
                    .pad_right = 0, .residual = true, .relu = true},
                   6);
  expect_int8_case({.c = 13, .h = 14, .w = 14, .m = 96, .kh = 1, .kw = 1, .stride_h = 2, .stride_w = 2, .pad_top = 0,
                    .pad_left = 0, .pad_bottom = 0, .pad_right = 0},
                   5);
  expect_int8_case({.n = 2, .c = 64, .h = 14, .w = 14, .m = 64, .stride_h = 2, .stride_w = 2, .residual = true}, 33);
  expect_int8_case({.c = 5, .w = 30, .m = 65, .kw = 5, .one_d = true}, 9);
  std::mt19937 rng(44);
  for (int i = 0; i < 20; ++i) {
    ConvCase c = random_case(rng);
    c.m += 63;  // 64 ... 103 filters
    expect_int8_case(c, 3000 + static_cast<uint32_t>(i) * 10);
  }
}

TEST(ConvOptimized, Int8ReferenceIsWithinItsQuantizationOfFloat32) {
  // Each product x * w moves by at most |x| s_w / 2 + |w| s_x / 2 + s_x s_w / 4 (s_w: the
  // filter's scale), bounded here with the largest |x| and the filter's largest |w| over its K
  // taps; float32's own rounding as optimized_test_util.h allows it.
  const ConvCase p{.c = 6, .h = 9, .w = 9, .m = 5, .stride_h = 2};
  const NodeCase c = with_input_scale(make_case(p, 11));
  const std::vector<float> x = c.inputs[0].tensor->values<float>();
  const std::vector<float> w = c.inputs[1].tensor->values<float>();
  const float s_x = std::get<float>(c.attrs.at("input_scale"));
  const std::vector<float> exact = c.make().run()[0].values<float>();
  const std::vector<float> int8 = c.make().run(1, int8_reference())[0].values<float>();
  const int64_t k = p.c * p.kh * p.kw;
  float x_max = 0.0f;
  for (float v : x) x_max = std::max(x_max, std::fabs(v));
  const size_t per_filter = exact.size() / static_cast<size_t>(p.m);
  for (int64_t m = 0; m < p.m; ++m) {
    float w_max = 0.0f;
    for (int64_t i = 0; i < k; ++i) w_max = std::max(w_max, std::fabs(w[m * k + i]));
    const double s_w = kernels::int8_scale(w_max);
    const double bound = k * (x_max * s_w / 2 + w_max * s_x / 2 + s_x * s_w / 4) +
                         (2.0 * k + 8.0) * std::ldexp(1.0, -24) * k * x_max * w_max;
    for (size_t i = m * per_filter; i < (m + 1) * per_filter; ++i) {
      EXPECT_LE(std::fabs(int8[i] - exact[i]), bound) << "at " << i;
      EXPECT_NE(int8[i], exact[i]) << "at " << i << ": not quantized";
    }
  }
}

TEST(ConvOptimized, Bf16LeavesConvsWithFewFiltersToFloat32) {
  // Below 64 filters packing the columns as pairs costs more than bf16 saves: float32 runs.
#if !defined(__x86_64__)
  GTEST_SKIP() << "bf16 kernels are x86's";
#endif
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    for (int64_t m : {1, 32, 63}) {
      const NodeCase c = make_case({.c = 16, .h = 14, .w = 14, .m = m}, 3);
      EXPECT_NE(chosen_kernel(c, kernels::Precision::kBf16).find("f32_im2col"), std::string::npos)
          << "M" << m << ": " << chosen_kernel(c, kernels::Precision::kBf16);
    }
    const NodeCase wide = make_case({.c = 16, .h = 14, .w = 14, .m = 64}, 3);
    EXPECT_NE(chosen_kernel(wide, kernels::Precision::kBf16).find("bf16_im2col"), std::string::npos)
        << chosen_kernel(wide, kernels::Precision::kBf16);
  }
}

TEST(ConvOptimized, UnsupportedCasesStayWithTheReference) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    // Grouped and depthwise convs.
    NodeCase grouped{.op = "Conv"};
    grouped.input(Tensor::f32({1, 4, 5, 5}, random_floats(100, 1)))
        .constant(Tensor::f32({4, 2, 3, 3}, random_floats(72, 2)))
        .attr("group", int64_t{2});
    EXPECT_EQ(chosen_kernel(grouped), "ref");
    // Runtime weights.
    NodeCase runtime_w{.op = "Conv"};
    runtime_w.input(Tensor::f32({1, 2, 5, 5}, random_floats(50, 1))).input(Tensor::f32({3, 2, 3, 3}, random_floats(54, 2)));
    EXPECT_EQ(chosen_kernel(runtime_w), "ref");
    // 3-D convs.
    NodeCase conv3d{.op = "Conv"};
    conv3d.input(Tensor::f32({1, 2, 4, 4, 4}, random_floats(128, 1)))
        .constant(Tensor::f32({3, 2, 2, 2, 2}, random_floats(48, 2)));
    EXPECT_EQ(chosen_kernel(conv3d), "ref");
  }
  ScopedIsaCap reference(Isa::kReference);
  NodeCase plain{.op = "Conv"};
  plain.input(Tensor::f32({1, 2, 5, 5}, random_floats(50, 1))).constant(Tensor::f32({3, 2, 3, 3}, random_floats(54, 2)));
  EXPECT_EQ(chosen_kernel(plain), "ref");
}

}  // namespace
}  // namespace omni::testing
