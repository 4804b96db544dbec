// Did a trial do the task? The paper's sub-goals, measured on the simulated world:
//   target   the palm came within grasp distance of the object (SyntheticScene::within_grasp)
//   pick     the object became held
//   success  the object held at least `lift` above where it rests on the table, for `hold_s`
//            without a break, before the trial's time limit
// Fed one world state per tick; a pure function of that sequence (tested on hand-made
// trajectories that pick and that miss).
#pragma once

#include <opencv2/core.hpp>

namespace omni::robot {

struct TrialOutcome {
  bool target = false, pick = false, success = false;
  double target_s = -1, pick_s = -1, success_s = -1;  // when each was first reached (-1: never)
};

class SuccessJudge {
 public:
  explicit SuccessJudge(double lift = 0.05, double hold_s = 1.0) : lift_(lift), hold_s_(hold_s) {}

  // The world at `t` seconds since the trial's start; rest_height: the object's centre height
  // when it lies on the table.
  void observe(double t, const cv::Vec3d& palm, const cv::Vec3d& object, bool held, double rest_height);

  const TrialOutcome& outcome() const { return outcome_; }
  bool done() const { return outcome_.success; }

 private:
  double lift_, hold_s_;
  double lifted_since_ = -1;
  TrialOutcome outcome_;
};

}  // namespace omni::robot
