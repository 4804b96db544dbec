// ACT temporal ensembling against numbers computed by hand (weights exp(-k i), i = 0 the
// oldest prediction covering the step, normalized).
#include <gtest/gtest.h>

#include <vector>

#include "omni/error.h"

#include "loop/temporal_ensembler.h"

namespace omni::robot {
namespace {

TEST(TemporalEnsembler, WeighsTheOldestPredictionMost) {
  TemporalEnsembler e(3, 1, 0.5);
  EXPECT_TRUE(e.add(0, std::vector<float>{1, 2, 3}));
  EXPECT_TRUE(e.add(1, std::vector<float>{10, 20, 30}));
  EXPECT_TRUE(e.add(2, std::vector<float>{100, 200, 300}));
  std::vector<double> out(1);
  // Step 2: chunk 0 says 3 (weight 1), chunk 1 says 20 (e^-0.5), chunk 2 says 100 (e^-1).
  ASSERT_TRUE(e.action_at(2, out));
  EXPECT_NEAR(out[0], 26.295731210121687, 1e-5);
  EXPECT_EQ(e.coverage(2), 3u);
  // Step 3: chunk 1 (30, weight 1) and chunk 2 (200, weight e^-0.5).
  ASSERT_TRUE(e.action_at(3, out));
  EXPECT_NEAR(out[0], 94.18191369568473, 1e-5);
  // Step 0: only chunk 0 covers it.
  ASSERT_TRUE(e.action_at(0, out));
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  // Step 5: nothing covers it; out stays as it was.
  out[0] = -7;
  EXPECT_FALSE(e.action_at(5, out));
  EXPECT_EQ(out[0], -7);
  EXPECT_EQ(e.coverage(5), 0u);
}

TEST(TemporalEnsembler, ZeroKIsThePlainMean) {
  TemporalEnsembler e(2, 2, 0.0);
  e.add(4, std::vector<float>{1, 2, 3, 4});  // steps 4, 5
  e.add(5, std::vector<float>{7, 8, 9, 10});  // steps 5, 6
  std::vector<double> out(2);
  ASSERT_TRUE(e.action_at(5, out));
  EXPECT_DOUBLE_EQ(out[0], (3.0 + 7.0) / 2);
  EXPECT_DOUBLE_EQ(out[1], (4.0 + 8.0) / 2);
  ASSERT_TRUE(e.action_at(6, out));
  EXPECT_DOUBLE_EQ(out[0], 9.0);
  EXPECT_DOUBLE_EQ(out[1], 10.0);
}

TEST(TemporalEnsembler, TheRingDropsTheOldestChunk) {
  TemporalEnsembler e(2, 1, 0.5);
  e.add(0, std::vector<float>{1, 2});
  e.add(1, std::vector<float>{10, 20});
  e.add(2, std::vector<float>{300, 400});  // evicts chunk 0 (it covered steps 0 and 1 only)
  std::vector<double> out(1);
  EXPECT_FALSE(e.action_at(0, out));
  ASSERT_TRUE(e.action_at(2, out));
  EXPECT_NEAR(out[0], (20.0 + 300.0 * 0.6065306597126334) / (1.0 + 0.6065306597126334), 1e-4);
  // Steps skipped by the policy (a stale camera) leave gaps: still covered by older chunks.
  e.add(5, std::vector<float>{4000, 5000});
  ASSERT_TRUE(e.action_at(3, out));  // chunk 2 only
  EXPECT_DOUBLE_EQ(out[0], 400.0);
  EXPECT_FALSE(e.action_at(4, out));
}

TEST(TemporalEnsembler, IgnoresAChunkThatIsNotNewer) {
  TemporalEnsembler e(3, 1, 0.01);
  EXPECT_TRUE(e.add(3, std::vector<float>{1, 1, 1}));
  EXPECT_FALSE(e.add(3, std::vector<float>{9, 9, 9}));
  EXPECT_FALSE(e.add(2, std::vector<float>{9, 9, 9}));
  std::vector<double> out(1);
  ASSERT_TRUE(e.action_at(3, out));
  EXPECT_DOUBLE_EQ(out[0], 1.0);
  e.clear();
  EXPECT_FALSE(e.action_at(3, out));
  EXPECT_TRUE(e.add(0, std::vector<float>{2, 2, 2}));
}

TEST(TemporalEnsembler, RejectsBadSizes) {
  EXPECT_THROW(TemporalEnsembler(0, 1, 0.01), Error);
  EXPECT_THROW(TemporalEnsembler(2, 1, -1.0), Error);
  TemporalEnsembler e(2, 2, 0.01);
  EXPECT_THROW(e.add(0, std::vector<float>{1, 2, 3}), Error);
  std::vector<double> out(3);
  EXPECT_THROW(e.action_at(0, out), Error);
}

}  // namespace
}  // namespace omni::robot
