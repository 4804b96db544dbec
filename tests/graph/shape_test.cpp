#include <gtest/gtest.h>

#include "omni/error.h"
#include "omni/graph/shape.h"

namespace omni::graph {
namespace {

TEST(Shape, NumelMultipliesDims) {
  EXPECT_EQ(numel({}), 1);
  EXPECT_EQ(numel({2, 3, 4}), 24);
  EXPECT_EQ(numel({5, 0, 7}), 0);
}

TEST(Shape, NumelRejectsNegativeAndHugeShapes) {
  EXPECT_THROW(numel({2, -1}), Error);
  EXPECT_THROW(numel({int64_t{1} << 30, int64_t{1} << 30}), Error);
  EXPECT_THROW(numel({INT64_MAX, 2}), Error);
  EXPECT_THROW(byte_size({int64_t{1} << 41}, DType::kFloat32), Error);
}

TEST(Shape, NormalizeAxisAcceptsNegativeAxes) {
  EXPECT_EQ(normalize_axis(-1, 4, "t"), 3);
  EXPECT_EQ(normalize_axis(-4, 4, "t"), 0);
  EXPECT_EQ(normalize_axis(2, 4, "t"), 2);
  EXPECT_THROW(normalize_axis(4, 4, "t"), Error);
  EXPECT_THROW(normalize_axis(-5, 4, "t"), Error);
}

TEST(Shape, BroadcastFollowsNumpy) {
  EXPECT_EQ(broadcast_shapes({2, 3, 4}, {3, 1}), (Shape{2, 3, 4}));
  EXPECT_EQ(broadcast_shapes({}, {5}), (Shape{5}));
  EXPECT_EQ(broadcast_shapes({1, 5}, {4, 1}), (Shape{4, 5}));
  EXPECT_EQ(broadcast_shapes({0, 1}, {1, 3}), (Shape{0, 3}));
  EXPECT_THROW(broadcast_shapes({2, 3}, {4}), Error);
}

TEST(Shape, StridesAreRowMajor) {
  EXPECT_EQ(strides_of({2, 3, 4}), (std::vector<int64_t>{12, 4, 1}));
  EXPECT_EQ(strides_of({}), (std::vector<int64_t>{}));
}

}  // namespace
}  // namespace omni::graph
