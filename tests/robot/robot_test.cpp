// make_robot over the simulated limbs: DOF concatenation, limits and their errors, the
// first-order tracker on the loop clock, and the injected link faults.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "robot/robot.h"

namespace omni::robot {
namespace {

constexpr Nanos kMs = 1'000'000;

Params parse(const std::string& yaml) { return Params(YAML::Load(yaml), "robot"); }

const char* kArmAndHand = R"(
limbs:
  - {driver: sim_arm, name: right_arm, initial: [0, 0.5, 0, 1, 0, 0, 0], time_constant_s: 0.1, max_velocity: 1.0,
     limits: {lower: [-3, -3, -3, -3, -3, -3, -3], upper: [3, 3, 3, 3, 3, 3, 3], max_step: 0.05}}
  - {driver: sim_hand, name: right_hand, time_constant_s: 0.1, max_velocity: 1.0,
     limits: {lower: [0, 0, 0, 0, 0, 0], upper: [1, 1, 1, 1, 1, 1], max_step: [0.1, 0.1, 0.1, 0.1, 0.1, 0.2]}}
)";

std::string config_error(const std::string& yaml, SimulatedClock& clock) {
  try {
    make_robot(parse(yaml), LimbContext{&clock, ""});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Robot, ConcatenatesLimbsAndLimits) {
  SimulatedClock clock;
  auto robot = make_robot(parse(kArmAndHand), LimbContext{&clock, ""});
  ASSERT_EQ(robot->dof(), 13u);
  ASSERT_EQ(robot->num_limbs(), 2u);
  EXPECT_EQ(robot->limb(0).name(), "right_arm");
  EXPECT_EQ(robot->limb(1).dof(), 6u);
  const JointLimits& l = robot->limits();
  EXPECT_EQ(l.lower[7], 0);
  EXPECT_EQ(l.upper[12], 1);
  EXPECT_EQ(l.max_step[0], 0.05);
  EXPECT_EQ(l.max_step[12], 0.2);
  EXPECT_EQ(l.max_velocity[3], 1.0);  // the default
  robot->connect();
  std::vector<double> q(13);
  robot->read(q);
  EXPECT_EQ(q[1], 0.5);
  EXPECT_EQ(q[3], 1.0);
  EXPECT_EQ(q[7], 0.0);
}

TEST(Robot, SimLimbTracksOnTheLoopClock) {
  SimulatedClock clock;
  auto robot = make_robot(parse(kArmAndHand), LimbContext{&clock, ""});
  robot->connect();
  std::vector<double> q(13), target(13, 0.0);
  robot->read(q);
  target = q;
  target[0] = 0.01;  // a small step: first order, below the velocity limit
  target[7] = 1.0;   // a big one: velocity limited (1 per second)
  robot->command(target);
  clock.set(100 * kMs);
  robot->read(q);
  EXPECT_NEAR(q[0], 0.01 * (1 - std::exp(-1.0)), 1e-12);  // one time constant
  EXPECT_NEAR(q[7], 0.1, 1e-12);                          // 1/s for 0.1 s
  // Reading again at the same time changes nothing; time does not run without the clock.
  std::vector<double> again(13);
  robot->read(again);
  EXPECT_EQ(again, q);
  // Hold: stop where it is.
  robot->hold();
  clock.set(500 * kMs);
  robot->read(again);
  EXPECT_EQ(again, q);
}

TEST(Robot, LimitErrorsNameTheKey) {
  SimulatedClock clock;
  EXPECT_EQ(config_error("limbs: []", clock), "robot.limbs: missing (list the robot's arms and hands)");
  EXPECT_EQ(config_error("limbs: [{driver: sim_arm, name: a, limits: {lower: [0], upper: [1]}}]", clock),
            "robot.limbs[0].limits.lower: has 1 values, the limb has 7 DOF");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, limits: {lower: [0,0,0,0,0,1], upper: [1,1,1,1,1,1]}}]", clock),
            "robot.limbs[0].limits.lower: element 5 is not below upper");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, limits: {lower: [0,0,0,0,0,0], upper: [1,1,1,1,1,1], max_step: -1}}]", clock),
            "robot.limbs[0].limits.max_step: must be positive");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, limits: {lower: [0,0,0,0,0,0], upper: [1,1,1,1,1,1], max_velcity: 1}}]", clock),
            "unknown config key(s): robot.limbs[0].limits.max_velcity");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, spead: 2, limits: {lower: [0,0,0,0,0,0], upper: [1,1,1,1,1,1]}}]", clock),
            "unknown config key(s): robot.limbs[0].spead");
  EXPECT_NE(config_error("limbs: [{driver: warp_drive, name: w}]", clock).find("robot.limbs[0].driver: unknown 'warp_drive'"),
            std::string::npos);
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, dof: 0}]", clock), "robot.limbs[0].dof: must be from 1 to 64");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, initial: [1, 2]}]", clock),
            "robot.limbs[0].initial: has 2 values, the limb has 6 DOF");
  EXPECT_EQ(config_error("limbs: [{driver: sim_hand, name: h, link_loss_at_s: -1}]", clock),
            "robot.limbs[0].link_loss_at_s: must be a time >= 0 in seconds");
}

TEST(Robot, InjectedLinkLossThrowsLinkErrorUntilRestored) {
  SimulatedClock clock;
  auto robot = make_robot(parse(R"(
limbs:
  - {driver: sim_hand, name: right_hand, link_loss_at_s: 1.0, link_restore_at_s: 2.0,
     limits: {lower: [0, 0, 0, 0, 0, 0], upper: [1, 1, 1, 1, 1, 1]}}
)"),
                          LimbContext{&clock, ""});
  robot->connect();
  std::vector<double> q(6);
  robot->read(q);
  clock.set(1500 * kMs);
  EXPECT_THROW(robot->read(q), LinkError);
  EXPECT_THROW(robot->command(q), LinkError);
  EXPECT_THROW(robot->connect(), LinkError);
  robot->hold();  // never throws
  clock.set(2000 * kMs);
  EXPECT_THROW(robot->read(q), LinkError);  // still disconnected: connect first
  robot->connect();
  EXPECT_NO_THROW(robot->read(q));
}

TEST(Robot, InjectedStallIsPermanent) {
  SimulatedClock clock;
  auto robot = make_robot(parse(R"(
limbs:
  - {driver: sim_arm, name: right_arm, stall_at_s: 0.5, limits: {lower: [-1,-1,-1,-1,-1,-1,-1], upper: [1,1,1,1,1,1,1]}}
)"),
                          LimbContext{&clock, ""});
  robot->connect();
  std::vector<double> q(7);
  robot->read(q);
  clock.set(600 * kMs);
  try {
    robot->read(q);
    FAIL() << "no LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("right_arm"), std::string::npos) << e.what();
  }
  EXPECT_THROW(robot->connect(), LinkError);
}

}  // namespace
}  // namespace omni::robot
