// The setup builder: what every mode of omni-robot drives, built from the config for one
// episode or trial: the loop's clock (wall or simulated), the synthetic world (when the
// config has a scene section; episode i draws its world from scene.seed + i), the robot
// (its limbs, not connected yet) and the cameras in a given view order. `run`, `record` and
// `eval` build one each (eval and record one per trial / episode, so each starts from the
// config's initial state), then compose the control loop's stages over it.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/synthetic_scene.h"
#include "core/clock.h"
#include "core/params.h"
#include "loop/control_loop.h"
#include "loop/state_mailbox.h"
#include "robot/robot.h"

namespace omni::robot {

class Rig {
 public:
  // views: the camera names in the order the loop wants them (a model's camera_names); empty:
  // the config's order. check_robot (optional) sees the robot before any camera opens (a
  // model's DOF check). A ConfigError names cameras[i] for a view that is not wanted, given
  // twice or missing, and the robot section's problems.
  using RobotCheck = std::function<void(const Params& robot_section, const Robot& robot)>;
  Rig(const Params& config, const LoopSettings& settings, const std::string& config_dir,
      const std::vector<std::string>& views, std::int64_t episode, const RobotCheck& check_robot = {});

  Clock& clock() { return simulated_ ? static_cast<Clock&>(simulated_clock_) : wall_clock_; }
  SimulatedClock& simulated_clock() { return simulated_clock_; }
  const Clock& stopwatch() const { return wall_clock_; }  // stage latencies (never fed back)
  bool simulated() const { return simulated_; }

  Robot& robot() { return *robot_; }
  StateMailbox& robot_state() { return robot_state_; }
  const std::vector<Camera*>& cameras() const { return camera_pointers_; }
  std::vector<std::string> camera_names() const;
  // The synthetic world, or null without a scene section.
  SyntheticScene* scene() { return scene_.get(); }

  // One frame of every view (the rig's view order), taken before the loop starts: what the
  // task interpreter looks at. With the synthetic scene the robot is drawn at the scene's home
  // state (where the configs start the robot; it is not connected yet). A file source gives
  // its first frame here, the loop starts at its second. Throws omni::Error when a camera
  // fails or has ended.
  std::vector<cv::Mat> first_frames();

  // Runs `run` on this rig's clock (simulated or realtime scheduler).
  void drive(const Schedule& run, const RunLimits& limits);

 private:
  bool simulated_;
  RealtimeClock wall_clock_;
  SimulatedClock simulated_clock_{0};
  std::shared_ptr<SyntheticScene> scene_;
  std::unique_ptr<Robot> robot_;
  StateMailbox robot_state_;
  std::vector<std::unique_ptr<Camera>> cameras_;
  std::vector<Camera*> camera_pointers_;
};

}  // namespace omni::robot
