// No heap allocation inside the loop's stages after warm-up: the three stages of a real
// closed loop (test-pattern cameras, the mask pipeline, the tiny policy, the simulated
// robot, the action log) driven tick by tick on the simulated clock, the allocations of
// each stage counted.
#include <gtest/gtest.h>

#include <algorithm>

#include "allocation_counter.h"
#include "loop/control_loop.h"
#include "loop/rig.h"
#include "policy/policy_stage.h"
#include "loop_fixture.h"

namespace omni::robot {
namespace {

using omni::testing::count_allocations;  // every malloc/new of the process (cv::Mat buffers too)

struct StageAllocations {
  long capture = 0, policy = 0, command = 0;
};

// The simulated scheduler's walk (loop/scheduler.cpp), counting each stage's allocations
// from `count_from` on.
StageAllocations drive(ControlLoop& loop, SimulatedClock& clock, Nanos until, Nanos count_from) {
  const LoopSettings& s = loop.settings();
  StageAllocations a;
  Nanos next_capture = loop.capture_start(), next_policy = loop.policy_start(), next_command = loop.command_start();
  const auto counted = [&](long& total, Nanos t, auto&& stage) {
    if (t < count_from) return stage();
    total += count_allocations(stage);
  };
  while (true) {
    const Nanos t = std::min({next_capture, next_policy, next_command});
    if (t >= until) return a;
    clock.set(t);
    if (t == next_capture) counted(a.capture, t, [&] { loop.capture_tick(t); }), next_capture += s.camera_period;
    if (t == next_policy) counted(a.policy, t, [&] { loop.action_tick(t); }), next_policy += s.policy_period;
    if (t == next_command) counted(a.command, t, [&] { loop.command_tick(t); }), next_command += s.command_period;
  }
}

// A closed loop over the tiny policy, the test-pattern cameras and the simulated robot,
// built the way run_mode.cpp builds it (the app's Rig and PolicyStage), masking as `masking` says.
struct ClosedLoop {
  explicit ClosedLoop(const std::string& masking) {
    model = testing::tiny_policy_model();
    testing::register_test_pattern_camera();
    YAML::Node yaml = YAML::Load(testing::loop_config(model));
    apply_override(yaml, "masking=" + masking);
    root = std::make_unique<Params>(yaml, "");
    policy = std::make_unique<Policy>(root->child("policy"), "");
    const PolicyInfo& info = policy->info();
    const LoopSettings settings = LoopSettings::from_config(root->child("rates"), root->child("smoothing"),
                                                            root->child("safety"), root->child("loop"));
    rig = std::make_unique<omni::robot::Rig>(*root, settings, "", info.camera_names, 0);
    pipeline = std::make_unique<ImagePipeline>(root->child("masking"), std::vector<std::string>{"hand", "apple"},
                                               info.camera_names, info.image_height, info.image_width, "");
    stage = std::make_unique<PolicyStage>(*pipeline, *policy, rig->stopwatch());
    actions = std::make_unique<ActionLog>((testing::scratch_dir("allocations") / "actions.npy").string(),
                                          rig->robot().dof());
    LoopDevices devices;
    devices.cameras = rig->cameras();
    devices.actor = stage.get();
    devices.robot = &rig->robot();
    devices.actions = actions.get();
    loop = std::make_unique<ControlLoop>(settings, std::move(devices), rig->clock(), rig->stopwatch(), rig->robot_state(),
                                         4096);
    loop->start(0);
  }
  ~ClosedLoop() { loop->finish(); }
  SimulatedClock& clock() { return rig->simulated_clock(); }
  const std::vector<Camera*>& cameras() const { return rig->cameras(); }

  std::string model;
  std::unique_ptr<Params> root;
  std::unique_ptr<Policy> policy;
  std::unique_ptr<omni::robot::Rig> rig;
  std::unique_ptr<ImagePipeline> pipeline;
  std::unique_ptr<PolicyStage> stage;
  std::unique_ptr<ActionLog> actions;
  std::unique_ptr<ControlLoop> loop;
};

TEST(LoopAllocations, NoneInCaptureAndCommandAfterWarmUp) {
  // Masking off: what is left is the loop's own code, the cameras, the packing and the runtime.
  ClosedLoop rig("{mode: none}");
  // 1 s of warm-up (first frames, first chunks), then 2 s counted.
  const StageAllocations a = drive(*rig.loop, rig.clock(), 3 * kNanosPerSecond, kNanosPerSecond);
  EXPECT_GT(rig.loop->commands_sent(), 250u);
  EXPECT_EQ(a.capture, 0) << "the capture stage allocated";
  EXPECT_EQ(a.command, 0) << "the command stage (ensembling, limits, safety, robot, action log) allocated";
  EXPECT_EQ(count_allocations([&] { rig.policy->run(); }), 0) << "Policy::run allocated";
}

TEST(LoopAllocations, NoneInThePolicyStageAfterWarmUp) {
  ClosedLoop rig("{mode: none}");
  const StageAllocations a = drive(*rig.loop, rig.clock(), 3 * kNanosPerSecond, kNanosPerSecond);
  std::vector<Frame> frames(rig.cameras().size());
  for (std::size_t i = 0; i < frames.size(); ++i) rig.cameras()[i]->grab(rig.clock().now(), frames[i]);
  rig.pipeline->process(frames, rig.policy->images());
  const long per_process = count_allocations([&] { rig.pipeline->process(frames, rig.policy->images()); });
  EXPECT_EQ(a.policy, 0) << "the policy stage allocated (of which ImagePipeline::process, mode none: "
                         << per_process << " per call)";
}

TEST(LoopAllocations, NoneInTheMaskPipelineAfterWarmUp) {
  // The paper's background mode: colour segmentation, optical-flow tracking, dilation.
  ClosedLoop rig("{mode: background, hand_dilation_px: 3, segmenter: {kind: color}, tracker: {kind: flow}}");
  const StageAllocations a = drive(*rig.loop, rig.clock(), 3 * kNanosPerSecond, kNanosPerSecond);
  EXPECT_EQ(a.capture, 0) << "the capture stage allocated";
  EXPECT_EQ(a.command, 0) << "the command stage allocated";
  EXPECT_EQ(a.policy, 0) << "the policy stage (ImagePipeline::process with masks) allocated";
}

}  // namespace
}  // namespace omni::robot
