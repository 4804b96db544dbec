// The last check before the robot: NaN/Inf, out of limits and too large a step are never
// sent; the filter answers the last safe command and counts the reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "omni/error.h"

#include "loop/safety.h"

namespace omni::robot {
namespace {

// An arm joint in [-1, 1] rad (max step 0.1) and a hand DOF in [0, 1] (max step 0.2).
JointLimits two_dof_limits() {
  JointLimits l;
  l.lower = {-1.0, 0.0};
  l.upper = {1.0, 1.0};
  l.max_step = {0.1, 0.2};
  l.max_velocity = {1.0, 1.0};
  l.max_acceleration = {4.0, 4.0};
  return l;
}

TEST(Safety, PassesASafeCommand) {
  SafetyFilter f(two_dof_limits());
  f.reset(std::vector<double>{0.0, 0.5});
  std::vector<double> out(2);
  EXPECT_EQ(f.filter(std::vector<double>{0.05, 0.6}, out), SafetyVerdict::kSafe);
  EXPECT_EQ(out, (std::vector<double>{0.05, 0.6}));
  EXPECT_EQ(f.counters().rejected(), 0u);
}

TEST(Safety, NanActionHoldsTheLastSafeCommand) {
  SafetyFilter f(two_dof_limits());
  f.reset(std::vector<double>{0.0, 0.5});
  std::vector<double> out(2);
  ASSERT_EQ(f.filter(std::vector<double>{0.05, 0.55}, out), SafetyVerdict::kSafe);
  EXPECT_EQ(f.filter(std::vector<double>{std::nan(""), 0.55}, out), SafetyVerdict::kNonFinite);
  EXPECT_EQ(out, (std::vector<double>{0.05, 0.55}));
  EXPECT_EQ(f.filter(std::vector<double>{0.05, std::numeric_limits<double>::infinity()}, out), SafetyVerdict::kNonFinite);
  EXPECT_EQ(out, (std::vector<double>{0.05, 0.55}));
  EXPECT_EQ(f.counters().by_verdict[static_cast<int>(SafetyVerdict::kNonFinite)], 2u);
  EXPECT_EQ(f.counters().last_dof, 1u);
}

TEST(Safety, OutOfLimitsHoldsAndIsNeverClamped) {
  SafetyFilter f(two_dof_limits());
  f.reset(std::vector<double>{0.95, 0.95});
  std::vector<double> out(2);
  EXPECT_EQ(f.filter(std::vector<double>{1.01, 0.95}, out), SafetyVerdict::kOutOfLimits);  // arm past upper
  EXPECT_EQ(out, (std::vector<double>{0.95, 0.95}));
  EXPECT_EQ(f.filter(std::vector<double>{0.95, 1.05}, out), SafetyVerdict::kOutOfLimits);  // hand past closed
  EXPECT_EQ(f.filter(std::vector<double>{0.95, -0.01}, out), SafetyVerdict::kOutOfLimits); // hand past open
  EXPECT_EQ(out, (std::vector<double>{0.95, 0.95}));
  // The limits themselves are allowed.
  EXPECT_EQ(f.filter(std::vector<double>{1.0, 1.0}, out), SafetyVerdict::kSafe);
  EXPECT_EQ(f.counters().checked, 4u);
  EXPECT_EQ(f.counters().rejected(), 3u);
  EXPECT_NE(f.summary().find("out of limits 3"), std::string::npos) << f.summary();
}

TEST(Safety, MaxStepHoldsTheLastSafeCommand) {
  SafetyFilter f(two_dof_limits());
  f.reset(std::vector<double>{0.0, 0.0});
  std::vector<double> out(2);
  EXPECT_EQ(f.filter(std::vector<double>{0.15, 0.0}, out), SafetyVerdict::kStepTooLarge);
  EXPECT_EQ(out, (std::vector<double>{0.0, 0.0}));
  // The step is measured from the last SAFE command, not from the rejected one.
  EXPECT_EQ(f.filter(std::vector<double>{0.09, 0.19}, out), SafetyVerdict::kSafe);
  EXPECT_EQ(f.filter(std::vector<double>{0.18, 0.19}, out), SafetyVerdict::kSafe);
  EXPECT_EQ(f.filter(std::vector<double>{0.18, 0.5}, out), SafetyVerdict::kStepTooLarge);
  EXPECT_EQ(out, (std::vector<double>{0.18, 0.19}));
  EXPECT_EQ(f.counters().last_verdict, SafetyVerdict::kStepTooLarge);
  EXPECT_DOUBLE_EQ(f.counters().last_value, 0.5);
}

TEST(Safety, FiniteCheckOfRawChunks) {
  EXPECT_TRUE(SafetyFilter::all_finite(std::vector<float>{0.f, -3.f, 1e30f}));
  EXPECT_FALSE(SafetyFilter::all_finite(std::vector<float>{0.f, std::nanf("")}));
  EXPECT_FALSE(SafetyFilter::all_finite(std::vector<float>{-std::numeric_limits<float>::infinity()}));
}

TEST(Safety, RejectsWrongSizes) {
  SafetyFilter f(two_dof_limits());
  std::vector<double> out(2);
  EXPECT_THROW(f.filter(std::vector<double>{0.0}, out), Error);
  EXPECT_THROW(f.reset(std::vector<double>{0.0, 0.0, 0.0}), Error);
}

}  // namespace
}  // namespace omni::robot
