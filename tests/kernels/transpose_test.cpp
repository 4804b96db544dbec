#include <gtest/gtest.h>

#include <cstring>
#include <numeric>

#include "op_test.h"

namespace omni::testing {
namespace {

std::vector<int64_t> iota64(size_t n, int64_t first = 0) {
  std::vector<int64_t> v(n);
  std::iota(v.begin(), v.end(), first);
  return v;
}

// Scatters each input element to where the permutation sends it (the kernel gathers instead).
template <typename T>
std::vector<T> transpose_by_scatter(const std::vector<T>& in, const Shape& shape, const std::vector<int64_t>& perm) {
  Shape out_shape(shape.size());
  for (size_t k = 0; k < perm.size(); ++k) out_shape[k] = shape[perm[k]];
  std::vector<T> out(in.size());
  for (size_t flat = 0; flat < in.size(); ++flat) {
    std::vector<int64_t> coord(shape.size());
    size_t rest = flat;
    for (size_t d = shape.size(); d-- > 0;) {
      coord[d] = static_cast<int64_t>(rest % shape[d]);
      rest /= shape[d];
    }
    size_t target = 0;
    for (size_t k = 0; k < perm.size(); ++k) target = target * out_shape[k] + coord[perm[k]];
    out[target] = in[flat];
  }
  return out;
}

TEST(Transpose, DefaultPermReversesDims) {
  auto out = OpTest("Transpose").input(Tensor::f32({2, 3}, {1, 2, 3, 4, 5, 6})).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2}));
  EXPECT_EQ(out[0].values<float>(), (std::vector<float>{1, 4, 2, 5, 3, 6}));
}

TEST(Transpose, DefaultPermOnRank3) {
  // x[i][j][k] = 100i + 10j + k over [2, 2, 3]; y[k][j][i] = x[i][j][k].
  auto out =
      OpTest("Transpose").input(Tensor::i64({2, 2, 3}, {0, 1, 2, 10, 11, 12, 100, 101, 102, 110, 111, 112})).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2, 2}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{0, 100, 10, 110, 1, 101, 11, 111, 2, 102, 12, 112}));
}

TEST(Transpose, ExplicitPermInt64) {
  // [2, 3, 2] with perm [1, 0, 2]: y[j][i][k] = x[i][j][k].
  auto out =
      OpTest("Transpose").input(Tensor::i64({2, 3, 2}, iota64(12))).attr("perm", std::vector<int64_t>{1, 0, 2}).run();
  EXPECT_EQ(out[0].shape, (Shape{3, 2, 2}));
  EXPECT_EQ(out[0].values<int64_t>(), (std::vector<int64_t>{0, 1, 6, 7, 2, 3, 8, 9, 4, 5, 10, 11}));
}

TEST(Transpose, OddShape4dMatchesScatter) {
  const Shape shape{3, 1, 7, 5};
  const std::vector<int64_t> perm{3, 1, 0, 2};
  const std::vector<float> x = random_floats(3 * 7 * 5, 7);
  auto out = OpTest("Transpose").input(Tensor::f32(shape, x)).attr("perm", perm).run();
  EXPECT_EQ(out[0].shape, (Shape{5, 1, 3, 7}));
  EXPECT_EQ(out[0].values<float>(), transpose_by_scatter(x, shape, perm));
}

TEST(Transpose, AllPermutationsOfRank3) {
  const Shape shape{2, 3, 4};
  const std::vector<int64_t> x = iota64(24, 100);
  std::vector<int64_t> perm{0, 1, 2};
  do {
    auto out = OpTest("Transpose").input(Tensor::i64(shape, x)).attr("perm", perm).run();
    EXPECT_EQ(out[0].shape, (Shape{shape[perm[0]], shape[perm[1]], shape[perm[2]]}));
    EXPECT_EQ(out[0].values<int64_t>(), transpose_by_scatter(x, shape, perm)) << "perm " << graph::to_string(perm);
  } while (std::next_permutation(perm.begin(), perm.end()));
}

TEST(Transpose, LargeTransposesMatchScatter) {
  // Past the cache-line blocks of index_util.h's transpose_blocks, with partial blocks at
  // both edges, for every element size: a K^T of attention ([S, H, d] -> [H, d, S]) and a
  // plain 2-D one.
  const Shape heads{37, 3, 21};
  const std::vector<int64_t> kt{1, 2, 0};
  const std::vector<float> x = random_floats(37 * 3 * 21, 11);
  EXPECT_EQ(OpTest("Transpose").input(Tensor::f32(heads, x)).attr("perm", kt).run()[0].values<float>(),
            transpose_by_scatter(x, heads, kt));
  const Shape square{19, 70};
  const std::vector<int64_t> swap{1, 0};
  const std::vector<int64_t> i64 = iota64(19 * 70, -500);
  EXPECT_EQ(OpTest("Transpose").input(Tensor::i64(square, i64)).attr("perm", swap).run()[0].values<int64_t>(),
            transpose_by_scatter(i64, square, swap));
  std::vector<int8_t> i8(19 * 70);
  for (size_t i = 0; i < i8.size(); ++i) i8[i] = static_cast<int8_t>(i * 7);
  EXPECT_EQ(OpTest("Transpose").input(Tensor::of<int8_t>(square, i8)).attr("perm", swap).run()[0].values<int8_t>(),
            transpose_by_scatter(i8, square, swap));
  std::vector<uint16_t> f16(19 * 70);  // float16 as bit patterns: the copy moves bytes
  for (size_t i = 0; i < f16.size(); ++i) f16[i] = static_cast<uint16_t>(0x3c00 + i);
  Tensor half{DType::kFloat16, square, std::vector<uint8_t>(f16.size() * 2)};
  std::memcpy(half.bytes.data(), f16.data(), half.bytes.size());
  EXPECT_EQ(OpTest("Transpose").input(half).attr("perm", swap).run()[0].values<uint16_t>(),
            transpose_by_scatter(f16, square, swap));
}

TEST(Transpose, BoolAndInt8Data) {
  auto b = OpTest("Transpose").input(Tensor::boolean({2, 3}, {true, false, false, true, true, false})).run();
  EXPECT_EQ(b[0].dtype, DType::kBool);
  EXPECT_EQ(b[0].values<uint8_t>(), (std::vector<uint8_t>{1, 1, 0, 1, 0, 0}));
  auto i8 = OpTest("Transpose").input(Tensor::of<int8_t>({3, 2}, {-1, 2, -3, 4, -5, 6})).run();
  EXPECT_EQ(i8[0].values<int8_t>(), (std::vector<int8_t>{-1, -3, -5, 2, 4, 6}));
}

TEST(Transpose, ScalarAndEmpty) {
  auto s = OpTest("Transpose").input(Tensor::f32({}, {4.5f})).run();
  EXPECT_EQ(s[0].shape, Shape{});
  EXPECT_EQ(s[0].values<float>(), (std::vector<float>{4.5f}));
  auto e = OpTest("Transpose").input(Tensor::f32({0, 3}, {})).run();
  EXPECT_EQ(e[0].shape, (Shape{3, 0}));
}

TEST(Transpose, RejectsBadPerm) {
  auto with_perm = [](std::vector<int64_t> perm) {
    return OpTest("Transpose").input(Tensor::f32({2, 3, 4}, random_floats(24, 1))).attr("perm", std::move(perm));
  };
  EXPECT_THROW(with_perm({0, 1}).build(), Error);        // too short
  EXPECT_THROW(with_perm({0, 1, 2, 3}).build(), Error);  // too long
  EXPECT_THROW(with_perm({0, 1, 1}).build(), Error);     // repeated
  EXPECT_THROW(with_perm({0, 1, 3}).build(), Error);     // out of range
  EXPECT_THROW(with_perm({-1, 0, 1}).build(), Error);    // negative
  EXPECT_THROW(OpTest("Transpose").input(Tensor::f32({2}, {1, 2})).attr("perm", int64_t{0}).build(), Error);  // type
}

}  // namespace
}  // namespace omni::testing
