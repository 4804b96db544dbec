// omni-robot run (run_closed_loop, realtime clock) for ten seconds on the real drivers,
// realman + inspire, against the fake devices, with faults along the way: the arm's link
// dropped, the controller stalled, garbage on the wire, the hand silent, a corrupted hand
// reply. The app must hold on each (no frames while the link is down), reconnect, and
// stream again to the end; the controller's 10 deg rule is never broken.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "fakes/fake_inspire_hand.h"
#include "fakes/fake_realman_controller.h"
#include "loop_fixture.h"
#include "tiny_policy.h"

namespace omni::robot {
namespace {

using namespace std::chrono_literals;

std::string drivers_config(const std::string& model, int realman_port, const std::string& hand_device) {
  return R"(
cameras:
  - {name: cam_wrist, source: test_pattern, width: 80, height: 64}
  - {name: cam_high, source: test_pattern, width: 80, height: 64}
robot:
  limbs:
    - {driver: realman, name: arm, host: 127.0.0.1, port: )" + std::to_string(realman_port) + R"(, dof: 7,
       reply_timeout_s: 0.1, connect_timeout_s: 0.2,
       limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1],
                max_step: 0.5, max_velocity: 2.0, max_acceleration: 20.0}}
    - {driver: inspire, name: hand, device: )" + hand_device + R"(, reply_timeout_s: 0.1,
       limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1],
                max_step: 0.5, max_velocity: 2.0, max_acceleration: 20.0}}
policy: {model: ")" + model + R"(", task: task_a}
task: {keep: [hand, apple]}
masking: {mode: background, hand_dilation_px: 3, segmenter: {kind: color}, tracker: {kind: flow}}
rates: {camera_hz: 30, policy_hz: 30, command_hz: 100}
safety: {watchdog: {reconnect_every_s: 0.3}}
loop: {clock: realtime}
outputs: {video: false, snapshot_every: 0, histogram: false}
)";
}

TEST(DriversEndToEnd, TenSecondsAgainstTheFakesWithFaults) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  fakes::FakeRealmanController arm;
  fakes::FakeInspireHand hand;
  const auto out = testing::scratch_dir("drivers_e2e");

  std::atomic<bool> done{false};
  std::uint64_t frames_before_drop = 0, frames_after_drop = 0, frames_at_last_fault = 0, writes_at_last_fault = 0;
  std::thread faults([&] {
    const auto start = std::chrono::steady_clock::now();
    const auto at = [&](auto t) { std::this_thread::sleep_until(start + t); };
    at(2500ms);
    frames_before_drop = arm.frames_accepted();
    arm.drop_link();
    at(2600ms);  // within the 0.3 s reconnect pause: held, nothing streams
    frames_after_drop = arm.frames_accepted();
    at(4000ms);
    arm.stall(true);
    at(4500ms);
    arm.stall(false);
    at(5500ms);
    arm.garbage(true);
    at(5800ms);
    arm.garbage(false);
    at(7000ms);
    hand.silent(true);
    at(7500ms);
    hand.silent(false);
    at(8500ms);
    hand.corrupt_replies(1);
    frames_at_last_fault = arm.frames_accepted();
    writes_at_last_fault = hand.angle_writes();
    done = true;
  });
  const int rc = testing::run_loop(drivers_config(model, arm.port(), hand.slave_path()), {}, out, 10.0);
  faults.join();
  ASSERT_EQ(rc, 0);
  ASSERT_TRUE(done);

  const auto metrics = out / "metrics.json";
  const double losses = testing::metric_counter(metrics, "link_losses");
  const double reconnects = testing::metric_counter(metrics, "reconnects");
  // drop, stall, garbage, silent, corrupt: five losses (a fault that also hits a reconnect
  // attempt is not a new loss; a busy machine may add a timeout of its own), each followed
  // by a reconnect before the end.
  EXPECT_GE(losses, 5) << testing::read_file(metrics);
  EXPECT_EQ(reconnects, losses);
  EXPECT_EQ(testing::metric_counter(metrics, "holds_robot_link_lost"), losses);
  EXPECT_GT(testing::metric_counter(metrics, "hold_ticks_robot_link_lost"), 0);
  // Held after the drop: the old link is gone and the reconnect waits 0.3 s (a frame or two
  // may have landed between the sample and the drop).
  EXPECT_LE(frames_after_drop - frames_before_drop, 3u);
  // Streaming again after the last fault, by both devices.
  EXPECT_GT(arm.frames_accepted(), frames_at_last_fault + 20);
  EXPECT_GT(hand.angle_writes(), writes_at_last_fault + 20);
  EXPECT_GE(arm.connections(), 4u);
  // The driver kept the controller's limits and spoke clean protocol throughout.
  EXPECT_EQ(arm.violations(), 0u) << arm.last_violation();
  EXPECT_EQ(arm.malformed_requests(), 0u) << arm.last_malformed();
  EXPECT_EQ(hand.bad_requests(), 0u);
  EXPECT_GT(testing::metric_counter(metrics, "commands_sent"), 400);
}

}  // namespace
}  // namespace omni::robot
