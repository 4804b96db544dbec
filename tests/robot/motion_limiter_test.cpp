// Velocity and acceleration limits on the ensembled targets, and the interpolation from the
// policy rate to the command rate, against hand-computed trajectories.
#include <gtest/gtest.h>

#include <vector>

#include "omni/error.h"

#include "loop/motion_limiter.h"

namespace omni::robot {
namespace {

constexpr Nanos kMs = 1'000'000;

double command(const MotionLimiter& m, Nanos t) {
  std::vector<double> out(m.dof());
  m.command_at(t, out);
  return out[0];
}

TEST(MotionLimiter, VelocityLimitBoundsEachPolicyStep) {
  // 1 rad/s, a generous acceleration, 100 ms policy steps: at most 0.1 rad per step.
  MotionLimiter m({1.0}, {100.0}, 100 * kMs);
  m.reset(0, std::vector<double>{0.0});
  m.set_target(0, std::vector<double>{1.0});
  EXPECT_DOUBLE_EQ(m.waypoint()[0], 0.1);
  EXPECT_DOUBLE_EQ(command(m, 0), 0.0);
  EXPECT_NEAR(command(m, 50 * kMs), 0.05, 1e-12);   // interpolated at the command rate
  EXPECT_NEAR(command(m, 100 * kMs), 0.1, 1e-12);
  EXPECT_NEAR(command(m, 250 * kMs), 0.1, 1e-12);   // held at the waypoint until the next target
  m.set_target(100 * kMs, std::vector<double>{1.0});
  EXPECT_NEAR(m.waypoint()[0], 0.2, 1e-12);
}

TEST(MotionLimiter, AccelerationLimitRampsTheVelocity) {
  // 10 rad/s^2 over 0.1 s steps: the velocity grows by at most 1 rad/s per step.
  MotionLimiter m({100.0}, {10.0}, 100 * kMs);
  m.reset(0, std::vector<double>{0.0});
  m.set_target(0, std::vector<double>{5.0});
  EXPECT_NEAR(m.waypoint()[0], 0.1, 1e-12);         // v = 1
  m.set_target(100 * kMs, std::vector<double>{5.0});
  EXPECT_NEAR(m.waypoint()[0], 0.1 + 0.2, 1e-12);   // v = 2
  m.set_target(200 * kMs, std::vector<double>{5.0});
  EXPECT_NEAR(m.waypoint()[0], 0.3 + 0.3, 1e-12);   // v = 3
  // Braking is limited too: a target behind it only slows it by 1 rad/s per step.
  m.set_target(300 * kMs, std::vector<double>{0.0});
  EXPECT_NEAR(m.waypoint()[0], 0.6 + 0.2, 1e-12);   // v = 2
}

TEST(MotionLimiter, ReachesAnEasyTargetExactly) {
  MotionLimiter m({1.0, 1.0}, {100.0, 100.0}, 100 * kMs);
  m.reset(0, std::vector<double>{0.5, -0.5});
  m.set_target(0, std::vector<double>{0.55, -0.52});
  EXPECT_NEAR(m.waypoint()[0], 0.55, 1e-12);
  EXPECT_NEAR(m.waypoint()[1], -0.52, 1e-12);
}

TEST(MotionLimiter, ANewTargetStartsFromTheCurrentCommand) {
  MotionLimiter m({1.0}, {100.0}, 100 * kMs);
  m.reset(0, std::vector<double>{0.0});
  m.set_target(0, std::vector<double>{1.0});         // heading for 0.1
  m.set_target(50 * kMs, std::vector<double>{0.0}); // at 0.05 now: turn around, no jump
  EXPECT_NEAR(command(m, 50 * kMs), 0.05, 1e-12);
  EXPECT_NEAR(m.waypoint()[0], 0.0, 1e-12);           // v from 1 to -0.5 is within 10 rad/s per step
  EXPECT_NEAR(command(m, 100 * kMs), 0.025, 1e-12);
}

TEST(MotionLimiter, RejectsMismatchedSizes) {
  EXPECT_THROW(MotionLimiter({1.0}, {1.0, 2.0}, 100 * kMs), Error);
  EXPECT_THROW(MotionLimiter({1.0}, {1.0}, 0), Error);
  MotionLimiter m({1.0}, {1.0}, 100 * kMs);
  EXPECT_THROW(m.reset(0, std::vector<double>{0.0, 1.0}), Error);
}

}  // namespace
}  // namespace omni::robot
