// Pad: the three modes on small cases written out by hand (numpy.pad's results), cropping
// with negative pads, reflection wider than the axis, random odd shapes against an index
// formula evaluated per element, and what the op refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "op_test.h"

namespace omni::testing {
namespace {

Tensor pads(const std::vector<int64_t>& v) { return Tensor::i64({static_cast<int64_t>(v.size())}, v); }

std::vector<float> pad1d(const std::vector<float>& x, int64_t begin, int64_t end, const std::string& mode,
                         float value = 0) {
  OpTest t("Pad");
  t.input(Tensor::f32({static_cast<int64_t>(x.size())}, x)).constant(pads({begin, end})).attr("mode", mode);
  if (mode == "constant") t.constant(Tensor::f32({}, {value}));
  return t.run()[0].values<float>();
}

TEST(Pad, ModesAsNumpyPadsThem) {
  const std::vector<float> x = {1, 2, 3};
  EXPECT_EQ(pad1d(x, 2, 1, "constant", 9), (std::vector<float>{9, 9, 1, 2, 3, 9}));
  EXPECT_EQ(pad1d(x, 2, 2, "reflect"), (std::vector<float>{3, 2, 1, 2, 3, 2, 1}));
  EXPECT_EQ(pad1d(x, 2, 2, "edge"), (std::vector<float>{1, 1, 1, 2, 3, 3, 3}));
  // np.pad([1, 2, 3], 5, mode="reflect"): the mirror repeats with period 2 (n - 1).
  EXPECT_EQ(pad1d(x, 5, 5, "reflect"), (std::vector<float>{2, 1, 2, 3, 2, 1, 2, 3, 2, 1, 2, 3, 2}));
  EXPECT_EQ(pad1d({7}, 2, 1, "reflect"), (std::vector<float>{7, 7, 7, 7}));
  // Negative pads crop.
  EXPECT_EQ(pad1d({1, 2, 3, 4, 5}, -1, -2, "constant"), (std::vector<float>{2, 3}));
  EXPECT_EQ(pad1d({1, 2, 3, 4, 5}, -2, 1, "edge"), (std::vector<float>{3, 4, 5, 5}));
}

TEST(Pad, TwoDimensionsAndTheDefaultValue) {
  // [[1, 2], [3, 4]] padded by one row on top and one column on the right, zeros.
  auto out = OpTest("Pad").input(Tensor::f32({2, 2}, {1, 2, 3, 4})).constant(pads({1, 0, 0, 1})).run();
  ASSERT_EQ(out[0].shape, (Shape{3, 3}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{0, 0, 0, 1, 2, 0, 3, 4, 0}));
  // int64 data pads with zeros too; an empty axis padded with the constant.
  auto ints = OpTest("Pad").input(Tensor::i64({1, 2}, {5, 6})).constant(pads({0, 1, 0, 0})).run();
  EXPECT_EQ(ints[0].values<int64_t>(), (std::vector<int64_t>{0, 5, 6}));
  auto empty = OpTest("Pad").input(Tensor::f32({0, 2}, {})).constant(pads({1, 0, 0, 0})).run();
  ASSERT_EQ(empty[0].shape, (Shape{1, 2}));
  EXPECT_EQ(empty[0].values<float>(), (std::vector<float>{0, 0}));
}

// out[o] of one axis from the input, by the definition (not the kernel's table).
int64_t reads(int64_t o, int64_t begin, int64_t n, const std::string& mode) {
  int64_t i = o - begin;
  if (i >= 0 && i < n) return i;
  if (mode == "constant") return -1;
  if (mode == "edge") return i < 0 ? 0 : n - 1;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;  // reflect once more until inside
  return i;
}

TEST(Pad, RandomOddShapesMatchTheDefinition) {
  std::mt19937 rng(11);
  for (const std::string mode : {"constant", "reflect", "edge"}) {
    for (int trial = 0; trial < 12; ++trial) {
      const int rank = 1 + static_cast<int>(rng() % 4);
      Shape in(rank), out(rank);
      std::vector<int64_t> p(2 * rank);
      for (int d = 0; d < rank; ++d) {
        in[d] = 2 + static_cast<int64_t>(rng() % 5);
        p[d] = static_cast<int64_t>(rng() % 6) - 1;
        p[d + rank] = static_cast<int64_t>(rng() % 6) - 1;
        out[d] = in[d] + p[d] + p[d + rank];
      }
      const std::vector<float> x = random_floats(static_cast<size_t>(graph::numel(in)), trial);
      OpTest t("Pad");
      t.input(Tensor::f32(in, x)).constant(pads(p)).attr("mode", mode);
      if (mode == "constant") t.constant(Tensor::f32({}, {-7.5f}));
      const auto y = t.run()[0];
      ASSERT_EQ(y.shape, out);
      const std::vector<float> got = y.values<float>();
      for (int64_t flat = 0; flat < graph::numel(out); ++flat) {
        int64_t rest = flat, src = 0, stride = 1;
        bool inside = true;
        for (int d = rank - 1; d >= 0; --d) {
          const int64_t i = reads(rest % out[d], p[d], in[d], mode);
          rest /= out[d];
          inside = inside && i >= 0;
          src += i * stride;
          stride *= in[d];
        }
        ASSERT_EQ(got[static_cast<size_t>(flat)], inside ? x[static_cast<size_t>(src)] : -7.5f)
            << mode << " trial " << trial << " at " << flat;
      }
    }
  }
}

TEST(Pad, Rejections) {
  const Tensor x = Tensor::f32({2, 3}, std::vector<float>(6));
  EXPECT_THROW(OpTest("Pad").input(x).constant(pads({1, 1})).build(), Error);              // 2 values for rank 2
  EXPECT_THROW(OpTest("Pad").input(x).constant(pads({0, -2, 0, -2})).build(), Error);     // crops 4 of 3
  EXPECT_THROW(OpTest("Pad").input(x).constant(pads({0, 1, 0, 1})).attr("mode", "wrap").build(), Error);
  EXPECT_THROW(OpTest("Pad").input(x).input(pads({0, 1, 0, 1})).build(), Error);          // pads at run time
  EXPECT_THROW(OpTest("Pad").input(x).constant(pads({0, 1, 0, 1})).input(Tensor::f32({}, {1})).build(), Error);
  EXPECT_THROW(OpTest("Pad").input(Tensor::f32({0, 2}, {})).constant(pads({1, 0, 0, 0})).attr("mode", "edge").build(),
               Error);  // nothing to repeat
}

}  // namespace
}  // namespace omni::testing
