// Conv: hand-checked cases (ONNX backend examples among them) and randomized cases against
// a naive conv written here differently from the kernel (explicit zero-padded copy of the
// input, double accumulation, one output element at a time).
#include <gtest/gtest.h>

#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<float> iota(size_t n, float start = 0.0f) {
  std::vector<float> v(n);
  std::iota(v.begin(), v.end(), start);
  return v;
}

struct Conv2dCase {
  int64_t n = 1, c = 1, h = 5, w = 5, m = 1, kh = 3, kw = 3, group = 1;
  int64_t stride_h = 1, stride_w = 1, dil_h = 1, dil_w = 1;
  int64_t pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;
  bool bias = false;
};

// The naive oracle: zero-pad a copy of the input, then sum each output's window.
std::vector<float> naive_conv2d(const Conv2dCase& p, const std::vector<float>& x, const std::vector<float>& w,
                                const std::vector<float>& b, Shape* out_shape) {
  const int64_t ph = p.h + p.pad_top + p.pad_bottom, pw = p.w + p.pad_left + p.pad_right;
  std::vector<float> padded(static_cast<size_t>(p.n * p.c * ph * pw), 0.0f);
  for (int64_t i = 0; i < p.n * p.c; ++i)
    for (int64_t r = 0; r < p.h; ++r)
      for (int64_t col = 0; col < p.w; ++col)
        padded[(i * ph + r + p.pad_top) * pw + col + p.pad_left] = x[(i * p.h + r) * p.w + col];
  const int64_t oh = (ph - ((p.kh - 1) * p.dil_h + 1)) / p.stride_h + 1;
  const int64_t ow = (pw - ((p.kw - 1) * p.dil_w + 1)) / p.stride_w + 1;
  *out_shape = {p.n, p.m, oh, ow};
  const int64_t cg = p.c / p.group, mg = p.m / p.group;
  std::vector<float> y;
  for (int64_t n = 0; n < p.n; ++n)
    for (int64_t m = 0; m < p.m; ++m)
      for (int64_t i = 0; i < oh; ++i)
        for (int64_t j = 0; j < ow; ++j) {
          double acc = p.bias ? b[m] : 0.0;
          for (int64_t cc = 0; cc < cg; ++cc) {
            const int64_t channel = (m / mg) * cg + cc;
            for (int64_t u = 0; u < p.kh; ++u)
              for (int64_t v = 0; v < p.kw; ++v)
                acc += double(w[((m * cg + cc) * p.kh + u) * p.kw + v]) *
                       padded[((n * p.c + channel) * ph + i * p.stride_h + u * p.dil_h) * pw + j * p.stride_w +
                              v * p.dil_w];
          }
          y.push_back(static_cast<float>(acc));
        }
  return y;
}

OpTest conv2d_op(const Conv2dCase& p, const std::vector<float>& x, const std::vector<float>& w,
                 const std::vector<float>& b) {
  OpTest t("Conv");
  t.input(Tensor::f32({p.n, p.c, p.h, p.w}, x)).constant(Tensor::f32({p.m, p.c / p.group, p.kh, p.kw}, w));
  if (p.bias) t.constant(Tensor::f32({p.m}, b));
  t.attr("strides", std::vector<int64_t>{p.stride_h, p.stride_w})
      .attr("dilations", std::vector<int64_t>{p.dil_h, p.dil_w})
      .attr("pads", std::vector<int64_t>{p.pad_top, p.pad_left, p.pad_bottom, p.pad_right})
      .attr("group", p.group);
  return t;
}

void expect_matches_naive(const Conv2dCase& p, uint32_t seed) {
  const auto x = random_floats(static_cast<size_t>(p.n * p.c * p.h * p.w), seed);
  const auto w = random_floats(static_cast<size_t>(p.m * (p.c / p.group) * p.kh * p.kw), seed + 1);
  const auto b = random_floats(static_cast<size_t>(p.m), seed + 2);
  Shape expected_shape;
  const auto expected = naive_conv2d(p, x, w, b, &expected_shape);
  auto out = conv2d_op(p, x, w, b).run();
  EXPECT_EQ(out[0].shape, expected_shape);
  EXPECT_TRUE(all_close(out[0].values<float>(), expected, 1e-5f, 1e-5f));
}

// ONNX backend test_basic_conv_with_padding / _without_padding.
TEST(Conv, OnnxBasicWithAndWithoutPadding) {
  auto padded = OpTest("Conv")
                    .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
                    .constant(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f)))
                    .attr("kernel_shape", std::vector<int64_t>{3, 3})
                    .attr("pads", std::vector<int64_t>{1, 1, 1, 1})
                    .run();
  EXPECT_EQ(padded[0].shape, (Shape{1, 1, 5, 5}));
  EXPECT_EQ(padded[0].values<float>(), (std::vector<float>{12,  21, 27, 33,  24,  33,  54,  63, 72,  51,  63,  99, 108,
                                                           117, 81, 93, 144, 153, 162, 111, 72, 111, 117, 123, 84}));
  auto valid = OpTest("Conv")
                   .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
                   .constant(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f)))
                   .run();
  EXPECT_EQ(valid[0].shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(valid[0].values<float>(), (std::vector<float>{54, 63, 72, 99, 108, 117, 144, 153, 162}));
}

// ONNX backend test_conv_with_strides_{padding,no_padding,and_asymmetric_padding}: 7x5 input.
TEST(Conv, OnnxStride2WithPads) {
  auto run = [](std::vector<int64_t> pads) {
    return OpTest("Conv")
        .input(Tensor::f32({1, 1, 7, 5}, iota(35)))
        .constant(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f)))
        .attr("strides", std::vector<int64_t>{2, 2})
        .attr("pads", pads)
        .run()[0];
  };
  auto symmetric = run({1, 1, 1, 1});
  EXPECT_EQ(symmetric.shape, (Shape{1, 1, 4, 3}));
  EXPECT_EQ(symmetric.values<float>(), (std::vector<float>{12, 27, 24, 63, 108, 81, 123, 198, 141, 112, 177, 124}));
  auto none = run({0, 0, 0, 0});
  EXPECT_EQ(none.shape, (Shape{1, 1, 3, 2}));
  EXPECT_EQ(none.values<float>(), (std::vector<float>{54, 72, 144, 162, 234, 252}));
  auto asymmetric = run({1, 0, 1, 0});
  EXPECT_EQ(asymmetric.shape, (Shape{1, 1, 4, 2}));
  EXPECT_EQ(asymmetric.values<float>(), (std::vector<float>{21, 33, 99, 117, 189, 207, 171, 183}));
}

// ONNX backend test_conv_with_autopad_same: SAME_LOWER, stride 2 on 5x5.
TEST(Conv, OnnxAutoPadSameLowerStride2) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
                 .constant(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f)))
                 .attr("auto_pad", std::string("SAME_LOWER"))
                 .attr("strides", std::vector<int64_t>{2, 2})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{12, 27, 24, 63, 108, 81, 72, 117, 84}));
}

// An even kernel needs one pad: SAME_UPPER puts it at the end, SAME_LOWER at the start.
TEST(Conv, AutoPadSameUpperAndLower1D) {
  auto run = [](const char* mode) {
    return OpTest("Conv")
        .input(Tensor::f32({1, 1, 6}, {1, 2, 3, 4, 5, 6}))
        .constant(Tensor::f32({1, 1, 2}, {1, 10}))
        .attr("auto_pad", std::string(mode))
        .run()[0];
  };
  auto upper = run("SAME_UPPER");
  EXPECT_EQ(upper.shape, (Shape{1, 1, 6}));
  EXPECT_EQ(upper.values<float>(), (std::vector<float>{21, 32, 43, 54, 65, 6}));
  EXPECT_EQ(run("SAME_LOWER").values<float>(), (std::vector<float>{10, 21, 32, 43, 54, 65}));
}

// 5x5 input, 2x2 kernel, stride 2: out = ceil(5/2) = 3, total pad (3-1)*2+2-5 = 1.
TEST(Conv, AutoPadSameOddSizeStride2) {
  auto run = [](const char* mode) {
    return OpTest("Conv")
        .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
        .constant(Tensor::f32({1, 1, 2, 2}, {1, 2, 3, 4}))
        .attr("auto_pad", std::string(mode))
        .attr("strides", std::vector<int64_t>{2, 2})
        .run()[0];
  };
  // Window (i, j) at rows 2i-pb.., cols 2j-pb..; x[r][c] = 5r + c, zero outside.
  auto expected = [](int64_t pb) {
    std::vector<float> y;
    for (int64_t i = 0; i < 3; ++i)
      for (int64_t j = 0; j < 3; ++j) {
        float acc = 0;
        const float w[2][2] = {{1, 2}, {3, 4}};
        for (int u = 0; u < 2; ++u)
          for (int v = 0; v < 2; ++v) {
            const int64_t r = 2 * i - pb + u, c = 2 * j - pb + v;
            if (r >= 0 && r < 5 && c >= 0 && c < 5) acc += w[u][v] * float(5 * r + c);
          }
        y.push_back(acc);
      }
    return y;
  };
  auto upper = run("SAME_UPPER");
  EXPECT_EQ(upper.shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(upper.values<float>(), expected(0));
  // Spot checks by hand: upper (2,2) sees only x[4][4] = 24 with weight 1; lower (0,0) sees only x[0][0]*4 = 0.
  EXPECT_EQ(upper.values<float>()[8], 24.0f);
  auto lower = run("SAME_LOWER");
  EXPECT_EQ(lower.values<float>(), expected(1));
  EXPECT_EQ(lower.values<float>()[1], 1 * 0 + 2 * 0 + 3 * 1 + 4 * 2);  // rows -1..0, cols 1..2
}

TEST(Conv, AutoPadValidDropsRemainder) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
                 .constant(Tensor::f32({1, 1, 3, 3}, std::vector<float>(9, 1.0f)))
                 .attr("auto_pad", std::string("VALID"))
                 .attr("strides", std::vector<int64_t>{2, 2})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{54, 72, 144, 162}));
}

// Dilation 2 with a 2x2 ones kernel: y[i][j] = x[i][j] + x[i][j+2] + x[i+2][j] + x[i+2][j+2] = 20i + 4j + 24.
TEST(Conv, Dilation2) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 1, 5, 5}, iota(25)))
                 .constant(Tensor::f32({1, 1, 2, 2}, {1, 1, 1, 1}))
                 .attr("dilations", std::vector<int64_t>{2, 2})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 3, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{24, 28, 32, 44, 48, 52, 64, 68, 72}));
}

// Two groups of 1x1 filters: y0 = 1*x0 + 2*x1, y1 = 3*x2 + 4*x3 (channels are constant planes).
TEST(Conv, Groups2) {
  std::vector<float> x;
  for (float v : {1.0f, 10.0f, 100.0f, 1000.0f}) x.insert(x.end(), 4, v);
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 4, 2, 2}, x))
                 .constant(Tensor::f32({2, 2, 1, 1}, {1, 2, 3, 4}))
                 .attr("group", int64_t{2})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 2, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{21, 21, 21, 21, 4300, 4300, 4300, 4300}));
}

// Depthwise 3x3 with pads 1: each channel c has an all-(c+1) kernel over a ones plane, so
// y = (c+1) * (number of in-bounds taps): 4 at corners, 6 at edges, 9 inside.
TEST(Conv, DepthwiseByHand) {
  std::vector<float> w;
  for (float c : {1.0f, 2.0f, 3.0f}) w.insert(w.end(), 9, c);
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 3, 3, 3}, std::vector<float>(27, 1.0f)))
                 .constant(Tensor::f32({3, 1, 3, 3}, w))
                 .attr("group", int64_t{3})
                 .attr("pads", std::vector<int64_t>{1, 1, 1, 1})
                 .run();
  const std::vector<float> taps = {4, 6, 4, 6, 9, 6, 4, 6, 4};
  std::vector<float> expected;
  for (float c : {1.0f, 2.0f, 3.0f})
    for (float t : taps) expected.push_back(c * t);
  EXPECT_EQ(out[0].values<float>(), expected);
}

// 1x1 conv with bias: y[m] = sum_c w[m][c] * x[c] + b[m] per pixel.
TEST(Conv, OneByOneWithBias) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 3, 1, 2}, {1, 2, 3, 4, 5, 6}))
                 .constant(Tensor::f32({2, 3, 1, 1}, {1, 0, -1, 0.5f, 0.5f, 0.5f}))
                 .constant(Tensor::f32({2}, {100, -100}))
                 .attr("kernel_shape", std::vector<int64_t>{1, 1})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 2, 1, 2}));
  // pixel 0: x = (1, 3, 5); pixel 1: x = (2, 4, 6)
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{100 - 4, 100 - 4, -100 + 4.5f, -100 + 6}));
}

TEST(Conv, OmittedBiasInputIsNoBias) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 1, 1, 3}, {1, 2, 3}))
                 .constant(Tensor::f32({1, 1, 1, 2}, {1, 1}))
                 .no_input()
                 .run();
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{3, 5}));
}

// 3-D: 2x2x2 ones over a 3x3x3 ones volume, pads 1 at the front only: depth 0 sees one plane.
TEST(Conv, ThreeDimensional) {
  auto out = OpTest("Conv")
                 .input(Tensor::f32({1, 1, 3, 3, 3}, std::vector<float>(27, 1.0f)))
                 .constant(Tensor::f32({1, 1, 2, 2, 2}, std::vector<float>(8, 1.0f)))
                 .attr("pads", std::vector<int64_t>{1, 0, 0, 0, 0, 0})
                 .run();
  EXPECT_EQ(out[0].shape, (Shape{1, 1, 3, 2, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{4, 4, 4, 4, 8, 8, 8, 8, 8, 8, 8, 8}));
}

TEST(Conv, RandomizedAgainstNaive) {
  std::vector<Conv2dCase> cases;
  cases.push_back({.n = 2,
                   .c = 3,
                   .h = 7,
                   .w = 9,
                   .m = 4,
                   .kh = 3,
                   .kw = 3,
                   .pad_top = 1,
                   .pad_left = 1,
                   .pad_bottom = 1,
                   .pad_right = 1,
                   .bias = true});
  cases.push_back({.n = 1,
                   .c = 4,
                   .h = 13,
                   .w = 11,
                   .m = 6,
                   .kh = 3,
                   .kw = 2,
                   .group = 2,
                   .stride_h = 2,
                   .stride_w = 3,
                   .pad_top = 2,
                   .pad_left = 0,
                   .pad_bottom = 1,
                   .pad_right = 3});
  cases.push_back({.n = 1,
                   .c = 5,
                   .h = 9,
                   .w = 10,
                   .m = 5,
                   .kh = 3,
                   .kw = 3,
                   .group = 5,
                   .dil_h = 2,
                   .dil_w = 3,
                   .pad_top = 2,
                   .pad_left = 3,
                   .pad_bottom = 2,
                   .pad_right = 3,
                   .bias = true});
  cases.push_back({.n = 1,
                   .c = 3,
                   .h = 17,
                   .w = 15,
                   .m = 8,
                   .kh = 7,
                   .kw = 7,
                   .stride_h = 2,
                   .stride_w = 2,
                   .pad_top = 3,
                   .pad_left = 3,
                   .pad_bottom = 3,
                   .pad_right = 3,
                   .bias = true});
  cases.push_back({.n = 3,
                   .c = 6,
                   .h = 1,
                   .w = 13,
                   .m = 3,
                   .kh = 1,
                   .kw = 5,
                   .group = 3,
                   .stride_w = 2,
                   .dil_w = 2,
                   .pad_left = 4,
                   .pad_right = 1});
  cases.push_back({.n = 1,
                   .c = 2,
                   .h = 3,
                   .w = 3,
                   .m = 2,
                   .kh = 3,
                   .kw = 3,
                   .pad_top = 5,
                   .pad_left = 4,
                   .pad_bottom = 3,
                   .pad_right = 6});  // pads beyond the kernel: whole rows of zeros
  uint32_t seed = 11;
  for (const Conv2dCase& p : cases) {
    SCOPED_TRACE("case with seed " + std::to_string(seed));
    expect_matches_naive(p, seed);
    seed += 10;
  }
}

TEST(Conv, BitwiseIdenticalForAnyThreadCount) {
  const Conv2dCase p{.n = 2,
                     .c = 8,
                     .h = 15,
                     .w = 14,
                     .m = 12,
                     .kh = 3,
                     .kw = 3,
                     .group = 2,
                     .pad_top = 1,
                     .pad_left = 1,
                     .pad_bottom = 1,
                     .pad_right = 1,
                     .bias = true};
  const auto x = random_floats(2 * 8 * 15 * 14, 1), w = random_floats(12 * 4 * 9, 2), b = random_floats(12, 3);
  SessionOptions one = OpTest::reference_options(), three = OpTest::reference_options();
  three.threads = 3;
  const auto a = conv2d_op(p, x, w, b).run(1, one)[0].bytes;
  const auto c = conv2d_op(p, x, w, b).run(1, three)[0].bytes;
  EXPECT_EQ(a, c);
}

OpTest conv_shapes(Shape x, Shape w) {
  OpTest t("Conv");
  t.input(Tensor::f32(x, std::vector<float>(static_cast<size_t>(graph::numel(x)))));
  t.constant(Tensor::f32(w, std::vector<float>(static_cast<size_t>(graph::numel(w)))));
  return t;
}

TEST(Conv, RejectsChannelMismatch) { EXPECT_THROW(conv_shapes({1, 3, 5, 5}, {2, 2, 3, 3}).build(), Error); }

TEST(Conv, RejectsBadGroup) {
  EXPECT_THROW(conv_shapes({1, 4, 5, 5}, {3, 1, 3, 3}).attr("group", int64_t{3}).build(), Error);  // 4 % 3
  EXPECT_THROW(conv_shapes({1, 4, 5, 5}, {3, 2, 3, 3}).attr("group", int64_t{2}).build(), Error);  // 3 filters
  EXPECT_THROW(conv_shapes({1, 4, 5, 5}, {4, 4, 3, 3}).attr("group", int64_t{0}).build(), Error);
}

TEST(Conv, RejectsWrongKernelShape) {
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("kernel_shape", std::vector<int64_t>{3, 2}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("kernel_shape", std::vector<int64_t>{3}).build(), Error);
}

TEST(Conv, RejectsBadAttributesAndShapes) {
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("strides", std::vector<int64_t>{1}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("strides", std::vector<int64_t>{0, 1}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("dilations", std::vector<int64_t>{1, -1}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("pads", std::vector<int64_t>{1, 1}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("pads", std::vector<int64_t>{-1, 0, 0, 0}).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("auto_pad", std::string("SAME")).build(), Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3})
                   .attr("auto_pad", std::string("SAME_UPPER"))
                   .attr("pads", std::vector<int64_t>{1, 1, 1, 1})
                   .build(),
               Error);
  EXPECT_THROW(conv_shapes({1, 1, 2, 5}, {1, 1, 3, 3}).build(), Error);  // window larger than input
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3}).build(), Error);     // rank mismatch
  EXPECT_THROW(conv_shapes({1, 5}, {1, 5}).build(), Error);              // no spatial dim
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {2, 1, 3, 3}).constant(Tensor::f32({3}, {0, 0, 0})).build(), Error);  // bias
  EXPECT_THROW(OpTest("Conv")
                   .input(Tensor::i64({1, 1, 3, 3}, std::vector<int64_t>(9)))
                   .constant(Tensor::i64({1, 1, 1, 1}, {1}))
                   .build(),
               Error);
  EXPECT_THROW(conv_shapes({1, 1, 5, 5}, {1, 1, 3, 3}).attr("ceil_mode", int64_t{1}).build(),
               Error);  // not a Conv attribute
}

TEST(Conv, RejectsMoreThanThreeSpatialDimsInTheReferenceKernel) {
  EXPECT_NO_THROW(conv_shapes({1, 1, 2, 2, 2, 2}, {1, 1, 1, 1, 1, 1}).build());    // valid ONNX...
  EXPECT_THROW(conv_shapes({1, 1, 2, 2, 2, 2}, {1, 1, 1, 1, 1, 1}).run(), Error);  // ...not run here
}

}  // namespace
}  // namespace omni::testing
