// The eval's success judge on hand-made trajectories: one that picks and lifts, one that
// reaches but never closes, one that lifts too briefly, one that drops the apple.
#include "eval/success_judge.h"

#include <gtest/gtest.h>

#include "eval/wilson_interval.h"

namespace omni::robot {
namespace {

constexpr double kRest = 0.035;  // the apple's centre on the table
constexpr double kDt = 1.0 / 30;
const cv::Vec3d kApple(0.0, 0.4, kRest);

// Feeds `ticks` ticks from `t`: palm and apple at fixed places, held or not.
double feed(SuccessJudge& judge, double t, int ticks, const cv::Vec3d& palm, const cv::Vec3d& apple, bool held) {
  for (int i = 0; i < ticks; ++i, t += kDt) judge.observe(t, palm, apple, held, kRest);
  return t;
}

TEST(SuccessJudge, APickAndLiftHeldForOneSecondSucceeds) {
  SuccessJudge judge(0.05, 1.0);
  double t = feed(judge, 0, 30, {0, 0.2, 0.2}, kApple, false);  // far away
  EXPECT_FALSE(judge.outcome().target);
  t = feed(judge, t, 10, kApple + cv::Vec3d(0, -0.04, 0.03), kApple, false);  // at the apple
  EXPECT_TRUE(judge.outcome().target);
  EXPECT_NEAR(judge.outcome().target_s, 1.0, 1e-9);
  EXPECT_FALSE(judge.outcome().pick);
  t = feed(judge, t, 5, kApple + cv::Vec3d(0, -0.04, 0.03), kApple, true);  // grasped, on the table
  EXPECT_TRUE(judge.outcome().pick);
  EXPECT_FALSE(judge.done());
  const cv::Vec3d up(0, 0, 0.10);
  t = feed(judge, t, 29, kApple + up, kApple + up, true);  // lifted, 0.93 s
  EXPECT_FALSE(judge.done());
  feed(judge, t, 2, kApple + up, kApple + up, true);
  EXPECT_TRUE(judge.done());
  EXPECT_TRUE(judge.outcome().success);
  EXPECT_GT(judge.outcome().success_s, judge.outcome().pick_s);
}

TEST(SuccessJudge, AHandThatReachesButNeverClosesOnlyHitsTheTarget) {
  SuccessJudge judge;
  feed(judge, 0, 300, kApple + cv::Vec3d(0, -0.04, 0.03), kApple, false);
  EXPECT_TRUE(judge.outcome().target);
  EXPECT_FALSE(judge.outcome().pick);
  EXPECT_FALSE(judge.outcome().success);
}

TEST(SuccessJudge, AMissFarFromTheAppleReachesNothing) {
  SuccessJudge judge;
  feed(judge, 0, 300, kApple + cv::Vec3d(0.1, 0, 0.03), kApple, false);
  EXPECT_FALSE(judge.outcome().target);
  EXPECT_EQ(judge.outcome().target_s, -1);
}

TEST(SuccessJudge, ALiftTooLowOrADropBreaksTheHold) {
  SuccessJudge judge(0.05, 1.0);
  const cv::Vec3d low(0, 0, 0.04), up(0, 0, 0.08);
  double t = feed(judge, 0, 60, kApple + low, kApple + low, true);  // held 4 cm up: not enough
  EXPECT_TRUE(judge.outcome().pick);
  EXPECT_FALSE(judge.done());
  t = feed(judge, t, 20, kApple + up, kApple + up, true);  // 0.67 s up ...
  t = feed(judge, t, 1, kApple, kApple, false);            // ... dropped ...
  t = feed(judge, t, 20, kApple + up, kApple + up, true);  // ... and 0.67 s again
  EXPECT_FALSE(judge.done()) << "the second of hold must be unbroken";
}

TEST(WilsonInterval, KnownValuesAndBounds) {
  const auto [lo, hi] = wilson_interval(16, 20);
  EXPECT_NEAR(lo, 0.584, 1e-3);
  EXPECT_NEAR(hi, 0.919, 1e-3);
  EXPECT_EQ(wilson_interval(0, 10).first, 0.0);
  EXPECT_NEAR(wilson_interval(0, 10).second, 0.278, 1e-3);
  EXPECT_EQ(wilson_interval(10, 10).second, 1.0);
}

}  // namespace
}  // namespace omni::robot
