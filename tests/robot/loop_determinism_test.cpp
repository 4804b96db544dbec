// Same config + same recorded-style input + simulated robot on the simulated clock = the
// same commands, bit for bit (the whole closed loop: cameras reading the robot, masks,
// policy, ensembling, limits, safety, the simulated limbs). And a short realtime run on the
// simulated robot completes and reports its metrics.
#include <gtest/gtest.h>

#include <cmath>

#include "loop_fixture.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

class LoopDeterminism : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = testing::tiny_policy_model();
    ASSERT_FALSE(model_.empty());
    dir_ = testing::scratch_dir("determinism");
  }
  std::string model_;
  std::filesystem::path dir_;
};

TEST_F(LoopDeterminism, SimulatedRunsRepeatBitForBit) {
  const std::string config = testing::loop_config(model_);
  ASSERT_EQ(testing::run_loop(config, {}, dir_ / "a", 3.0), 0);
  ASSERT_EQ(testing::run_loop(config, {}, dir_ / "b", 3.0), 0);
  const std::string a = testing::read_file(dir_ / "a" / "actions.npy");
  const std::string b = testing::read_file(dir_ / "b" / "actions.npy");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "two simulated runs sent different commands";

  const auto rows = testing::read_actions(dir_ / "a" / "actions.npy", 13);
  // 3 s at 100 Hz, less the wait for the first chunk.
  EXPECT_GT(rows.size(), 280u);
  EXPECT_LE(rows.size(), 300u);
  // The robot really moved: the commands change over the run (the policy's actions span
  // about +-2; the limiter moves at most 2 rad/s).
  double moved = 0;
  for (std::size_t d = 1; d <= 13; ++d) moved = std::max(moved, std::abs(rows.back()[d] - rows.front()[d]));
  EXPECT_GT(moved, 0.05);
  EXPECT_EQ(testing::metric_counter(dir_ / "a" / "metrics.json", "stale_camera_ticks"), 0);
  EXPECT_EQ(testing::metric_counter(dir_ / "a" / "metrics.json", "safety_checked"), static_cast<double>(rows.size()));

  // The comparison can fail: the other task's statistics give other commands.
  ASSERT_EQ(testing::run_loop(config, {"policy.task=task_b"}, dir_ / "c", 3.0), 0);
  EXPECT_FALSE(a == testing::read_file(dir_ / "c" / "actions.npy"));
}

TEST_F(LoopDeterminism, TargetsPastTheJointLimitsAreClampedNotHeld) {
  // The untrained tiny policy asks for about +-2 on every DOF; the hand's range here is 0..0.5
  // (as a trained one asks for 1.002 of a 0..1 closed hand): the targets are clamped to the
  // range, so the hand moves to its limit and the safety filter never has to hold.
  std::string config = testing::loop_config(model_);
  const std::string wide = "lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1]";
  config.replace(config.find(wide), wide.size(), "lower: [0, 0, 0, 0, 0, 0], upper: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]");
  ASSERT_EQ(testing::run_loop(config, {}, dir_ / "clamped", 2.0), 0);
  EXPECT_GT(testing::metric_counter(dir_ / "clamped" / "metrics.json", "targets_clamped_to_limits"), 0);
  EXPECT_EQ(testing::metric_counter(dir_ / "clamped" / "metrics.json", "safety_out_of_limits"), 0);
  const auto rows = testing::read_actions(dir_ / "clamped" / "actions.npy", 13);
  ASSERT_GT(rows.size(), 150u);
  for (const auto& row : rows) {
    for (std::size_t d = 8; d < 14; ++d) {
      EXPECT_GE(row[d], 0.0);
      EXPECT_LE(row[d], 0.5);
    }
  }
}

TEST_F(LoopDeterminism, AFailingCameraMakesTheLoopHoldAndItRecovers) {
  // cam_wrist throws from its 30th grab (1 s) to its 60th (2 s): the run goes on, holds, and
  // moves again once frames come back.
  const std::string config = testing::loop_config(model_);
  const std::string cameras = "cameras=[{name: cam_wrist, source: test_pattern, width: 80, height: 64, "
                              "fail_from_frame: 30, fail_until_frame: 60}, "
                              "{name: cam_high, source: test_pattern, width: 80, height: 64}]";
  ASSERT_EQ(testing::run_loop(config, {cameras}, dir_ / "unplugged", 3.0), 0);
  const fs::path metrics = dir_ / "unplugged" / "metrics.json";
  EXPECT_EQ(testing::metric_counter(metrics, "camera_errors"), 30);
  EXPECT_GT(testing::metric_counter(metrics, "policy_ticks_without_observation"), 0);
  EXPECT_EQ(testing::metric_counter(metrics, "holds_no_fresh_action"), 1);
  const auto rows = testing::read_actions(dir_ / "unplugged" / "actions.npy", 13);
  // Held (no command streamed) during the outage, after the action deadline; moving again after.
  std::size_t during = 0, after = 0;
  for (const auto& row : rows) {
    during += row[0] > 1.3 && row[0] < 2.0 ? 1 : 0;
    after += row[0] > 2.2 ? 1 : 0;
  }
  EXPECT_EQ(during, 0u);
  EXPECT_GT(after, 60u);
  double moved = 0;
  for (std::size_t d = 1; d <= 13; ++d) moved = std::max(moved, std::abs(rows.back()[d] - rows[rows.size() - after][d]));
  EXPECT_GT(moved, 1e-3);
}

TEST_F(LoopDeterminism, ClosedLoopOverARecordedEpisodeRepeatsBitForBit) {
  // Record 2 s of the scripted demonstration in the synthetic scene (omni-robot record),
  // then run the loop twice with those recorded frames as the cameras.
  std::string config = testing::loop_config(model_);
  config += "scene: {seed: 3, width: 80, height: 64}\nrecord: {episodes: 1, episode_s: 2, reset_s: 0.5}\n";
  YAML::Node rec = YAML::Load(config);
  apply_override(rec, "cameras=[{name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64}, "
                      "{name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}]");
  AppOptions options;
  options.output_dir = (dir_ / "episodes").string();
  options.quiet = true;
  ASSERT_EQ(run_record(Params(rec, ""), options), 0);
  const std::string episode = (dir_ / "episodes" / "episode_0.hdf5").string();
  ASSERT_TRUE(std::filesystem::exists(episode));

  const std::string cameras = "cameras=[{name: cam_high, source: hdf5, path: " + episode + "}, {name: cam_wrist, source: hdf5, path: " +
                              episode + "}]";
  // No duration: the run ends with the recording.
  ASSERT_EQ(testing::run_loop(config, {cameras}, dir_ / "rec_a", 0.0), 0);
  ASSERT_EQ(testing::run_loop(config, {cameras}, dir_ / "rec_b", 0.0), 0);
  const std::string a = testing::read_file(dir_ / "rec_a" / "actions.npy");
  ASSERT_GT(testing::read_actions(dir_ / "rec_a" / "actions.npy", 13).size(), 10u);
  EXPECT_TRUE(a == testing::read_file(dir_ / "rec_b" / "actions.npy")) << "two replays of one recording differ";
}

TEST_F(LoopDeterminism, RealtimeRunCompletesAndReportsMetrics) {
  const std::filesystem::path out = dir_ / "realtime";
  ASSERT_EQ(testing::run_loop(testing::loop_config(model_), {"loop.clock=realtime"}, out, 1.0), 0);
  const std::string json = testing::read_file(out / "metrics.json");
  for (const char* key : {"\"capture\"", "\"mask\"", "\"inference\"", "\"smoothing\"", "\"send\"",
                          "\"camera->command\"", "\"deadline_misses\"", "\"jitter\"", "\"p99_ms\""}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " missing from " << json;
  }
  EXPECT_GT(testing::metric_counter(out / "metrics.json", "policy_ticks"), 0);
  EXPECT_GT(testing::metric_counter(out / "metrics.json", "commands_sent"), 0);
  EXPECT_FALSE(testing::read_actions(out / "actions.npy", 13).empty());
}

}  // namespace
}  // namespace omni::robot
