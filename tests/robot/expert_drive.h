// The synthetic scene driven by its scripted expert at 30 Hz on a plain robot model (each
// tick the state moves `follow` of the way to the expert's target; 1: the target at once):
// what the scene and mask tests step through.
#pragma once

#include <vector>

#include "camera/synthetic_scene.h"
#include "teleop/scripted_expert.h"

namespace omni::robot::testing {

class ExpertDrive {
 public:
  explicit ExpertDrive(SyntheticScene& scene, double follow = 0.25)
      : scene_(scene), expert_(scene), follow_(follow), q_(scene.home().begin(), scene.home().end()), target_(q_.size()) {
    scene_.step(q_);
  }
  // `ticks` more ticks; returns the state after them.
  const std::vector<double>& advance(int ticks) {
    for (int i = 0; i < ticks; ++i) {
      expert_.target(q_, target_);
      for (std::size_t d = 0; d < q_.size(); ++d) q_[d] += (target_[d] - q_[d]) * follow_;
      scene_.step(q_);
    }
    return q_;
  }
  const std::vector<double>& state() const { return q_; }

 private:
  SyntheticScene& scene_;
  ScriptedExpert expert_;
  double follow_;
  std::vector<double> q_, target_;
};

}  // namespace omni::robot::testing
