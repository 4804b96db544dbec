// The watchdog alone (stale frames, slow inference, the action deadline, link loss), then in
// the closed loop over the tiny policy and the simulated robot: a stuck camera, a slow
// policy and a lost robot link each make the robot hold, and the run reports it.
#include <gtest/gtest.h>

#include <vector>

#include "loop/watchdog.h"
#include "loop_fixture.h"

namespace omni::robot {
namespace {

constexpr Nanos kMs = 1'000'000;

WatchdogSettings settings() {
  WatchdogSettings s;
  s.action_deadline = 100 * kMs;
  s.max_inference = 50 * kMs;
  s.stale_after = 66 * kMs;
  s.reconnect_every = 500 * kMs;
  return s;
}

TEST(Watchdog, StaleCameraSkipsTheTick) {
  Watchdog w(settings());
  EXPECT_TRUE(w.cameras_fresh(1000 * kMs, std::vector<Nanos>{990 * kMs, 934 * kMs}));
  EXPECT_FALSE(w.cameras_fresh(1000 * kMs, std::vector<Nanos>{990 * kMs, 933 * kMs}));  // one view 67 ms old
  EXPECT_EQ(w.counters().stale_camera_ticks, 1u);
  EXPECT_EQ(w.counters().worst_stale_age, 67 * kMs);
}

TEST(Watchdog, SlowPolicyAndTheActionDeadline) {
  Watchdog w(settings());
  // Before the first action the robot waits, counted apart from faults.
  EXPECT_EQ(w.hold_reason(0), HoldReason::kNoFreshAction);
  EXPECT_EQ(w.counters().startup_hold_ticks, 1u);
  EXPECT_EQ(w.counters().hold_entries[1], 0u);
  EXPECT_TRUE(w.inference_in_time(50 * kMs));
  EXPECT_FALSE(w.inference_in_time(51 * kMs));
  EXPECT_EQ(w.counters().slow_policy_ticks, 1u);
  w.action_accepted(100 * kMs);
  EXPECT_EQ(w.hold_reason(200 * kMs), HoldReason::kNone);
  EXPECT_EQ(w.hold_reason(201 * kMs), HoldReason::kNoFreshAction);
  EXPECT_EQ(w.hold_reason(211 * kMs), HoldReason::kNoFreshAction);
  EXPECT_EQ(w.counters().hold_entries[static_cast<int>(HoldReason::kNoFreshAction)], 1u);
  EXPECT_EQ(w.counters().hold_ticks[static_cast<int>(HoldReason::kNoFreshAction)], 2u);
  w.action_accepted(220 * kMs);
  EXPECT_EQ(w.hold_reason(230 * kMs), HoldReason::kNone);
  EXPECT_NE(w.report().find("slow policy: 1 chunks dropped"), std::string::npos) << w.report();
}

TEST(Watchdog, LostLinkHoldsUntilReconnected) {
  Watchdog w(settings());
  w.action_accepted(0);
  w.link_lost(10 * kMs);
  EXPECT_EQ(w.hold_reason(20 * kMs), HoldReason::kLinkLost);
  EXPECT_FALSE(w.should_reconnect(100 * kMs));  // not yet: every 500 ms
  EXPECT_TRUE(w.should_reconnect(510 * kMs));
  EXPECT_FALSE(w.should_reconnect(520 * kMs));
  w.link_restored();
  w.action_accepted(520 * kMs);
  EXPECT_EQ(w.hold_reason(530 * kMs), HoldReason::kNone);
  EXPECT_EQ(w.counters().link_losses, 1u);
  EXPECT_EQ(w.counters().reconnects, 1u);
}

TEST(Watchdog, ConfigDefaultsAndErrors) {
  const auto parse = [](const std::string& yaml) {
    return WatchdogSettings::from_config(Params(YAML::Load(yaml), "safety.watchdog"), 33 * kMs, 40 * kMs);
  };
  const WatchdogSettings d = parse("{}");
  EXPECT_EQ(d.stale_after, 66 * kMs);
  EXPECT_EQ(d.action_deadline, 240 * kMs);
  EXPECT_EQ(d.max_inference, 120 * kMs);
  EXPECT_EQ(parse("{action_deadline_s: 0.5}").action_deadline, 500 * kMs);
  EXPECT_THROW(parse("{action_deadline_s: 0}"), ConfigError);
  EXPECT_THROW(parse("{stale_camera_periods: 0.5}"), ConfigError);
  try {
    parse("{max_inference: 1}");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "unknown config key(s): safety.watchdog.max_inference");
  }
}

// --- in the closed loop (simulated clock: exact counts) ---------------------------------

class WatchdogLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = testing::tiny_policy_model();
    ASSERT_FALSE(model_.empty());
    dir_ = testing::scratch_dir("watchdog") / ::testing::UnitTest::GetInstance()->current_test_info()->name();
  }
  std::string model_;
  std::filesystem::path dir_;
};

TEST_F(WatchdogLoop, StuckCameraIsNeverFedToThePolicyAndTheRobotHolds) {
  // From frame 30 (t = 1 s) on, one view keeps its old stamp.
  ASSERT_EQ(testing::run_loop(testing::loop_config(model_),
                              {"cameras=[{name: cam_high, source: test_pattern}, "
                               "{name: cam_wrist, source: test_pattern, freeze_at_frame: 30}]"},
                              dir_, 2.0),
            0);
  const auto metrics = dir_ / "metrics.json";
  // Fresh until 1 s + 2 camera periods; the policy ticks at 1.005 + n/30 s after that are stale.
  EXPECT_GE(testing::metric_counter(metrics, "stale_camera_ticks"), 25);
  EXPECT_EQ(testing::metric_counter(metrics, "holds_no_fresh_action"), 1);
  EXPECT_GT(testing::metric_counter(metrics, "hold_ticks_no_fresh_action"), 50);
  // No command after the action deadline (6 policy periods after the last fresh chunk).
  const auto rows = testing::read_actions(dir_ / "actions.npy", 13);
  ASSERT_FALSE(rows.empty());
  EXPECT_LT(rows.back()[0], 1.0 + 0.067 + 0.2 + 0.02);
  EXPECT_GT(rows.back()[0], 1.0);
}

TEST_F(WatchdogLoop, LostLinkHoldsThenReconnects) {
  // The arm's link is down from 1.0 s to 1.3 s; the loop retries every 0.5 s.
  ASSERT_EQ(testing::run_loop(testing::loop_config(model_, "link_loss_at_s: 1.0, link_restore_at_s: 1.3, "), {}, dir_, 2.5), 0);
  const auto metrics = dir_ / "metrics.json";
  EXPECT_EQ(testing::metric_counter(metrics, "link_losses"), 1);
  EXPECT_EQ(testing::metric_counter(metrics, "reconnects"), 1);
  EXPECT_EQ(testing::metric_counter(metrics, "holds_robot_link_lost"), 1);
  EXPECT_GT(testing::metric_counter(metrics, "hold_ticks_robot_link_lost"), 40);
  const auto rows = testing::read_actions(dir_ / "actions.npy", 13);
  std::size_t before = 0, during = 0, after = 0;
  for (const auto& row : rows) {
    if (row[0] < 1.0) ++before;
    else if (row[0] < 1.5) ++during;  // the first retry is at 1.0 + 0.5 s
    else ++after;
  }
  EXPECT_GT(before, 50u);
  EXPECT_EQ(during, 0u);
  EXPECT_GT(after, 50u);
}

TEST_F(WatchdogLoop, SlowPolicyDropsEveryChunkAndTheRobotNeverMoves) {
  // On the real clock every inference takes longer than 1 us: all chunks are dropped.
  ASSERT_EQ(testing::run_loop(testing::loop_config(model_),
                              {"loop.clock=realtime", "safety.watchdog.max_inference_s=0.000001"}, dir_, 1.0),
            0);
  const auto metrics = dir_ / "metrics.json";
  EXPECT_GT(testing::metric_counter(metrics, "slow_policy_chunks_dropped"), 0);
  EXPECT_EQ(testing::metric_counter(metrics, "chunks_accepted"), 0);
  EXPECT_EQ(testing::metric_counter(metrics, "commands_sent"), 0);
  EXPECT_TRUE(testing::read_actions(dir_ / "actions.npy", 13).empty());
}

}  // namespace
}  // namespace omni::robot
