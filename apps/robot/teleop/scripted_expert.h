// The scripted teleoperator of the synthetic scene: a closed-loop expert. Each tick it reads
// the world (where the object is now, whether it is held) and the robot's measured state,
// and returns the next position target, so it recovers when the object moves (the dynamic
// variant's push) and never depends on the time since the start: every action it records is
// a function of what the cameras and the joints show, which is what a policy can learn.
//
// The law, in the palm's Cartesian space (joint targets by SyntheticScene::joints_for):
//   grasp point  g = object + (0, -0.04, 0.03): the palm just behind and above the object,
//                so the fingers close over it
//   reach        open hand, not yet at g: the goal is g raised by a funnel of the horizontal
//                error, h = clamp(2 (e_xy - 0.01), 0, 0.10): far away the palm comes in high,
//                near it descends onto g (a push widens e_xy and lifts it again)
//   close        the palm within kCloseRadius of g: close the hand, stay at g
//   lift         held: up to kLiftHeight, hand closed
//   miss         the hand closed (closure > 0.25) but the palm away from g and nothing held:
//                open the hand where it is, then reach again
// The target moves the palm from where it is towards the goal by at most kSpeed * kLead
// (first-order tracking at about kSpeed); the hand DOF are commanded fully open or closed.
#pragma once

#include <span>

#include "camera/synthetic_scene.h"

namespace omni::robot {

class ScriptedExpert {
 public:
  static constexpr double kSpeed = 0.25;        // m/s, the palm's cruising speed
  static constexpr double kLead = 0.1;          // s: the target leads the palm by this much motion
  static constexpr double kCloseRadius = 0.015; // m, palm to grasp point: close the hand
  static constexpr double kMissRadius = 0.03;   // m: a closed hand this far from g has missed
  static constexpr double kLiftHeight = 0.25;   // m, the palm's height once the object is held

  explicit ScriptedExpert(const SyntheticScene& scene) : scene_(scene) {}

  // q: the measured state (at least kStateDim values); target: as many values, those past
  // kStateDim copy q.
  void target(std::span<const double> q, std::span<double> target) const;

 private:
  const SyntheticScene& scene_;
};

}  // namespace omni::robot
