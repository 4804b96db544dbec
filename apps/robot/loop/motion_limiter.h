// From ensembled targets at the policy rate to a smooth command stream at the command rate.
//
// At each policy step the limiter moves its waypoint towards the new target with the
// velocity of one step clamped to +-max_velocity and its change from the previous step's
// velocity clamped to +-max_acceleration * dt (per DOF, robot.limbs[].limits). Between two
// policy steps the command is the straight line from where the command was when the target
// arrived to the new waypoint, reached one policy period later (linear interpolation: it
// adds one policy period of delay and never overshoots).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "core/clock.h"

namespace omni::robot {

class MotionLimiter {
 public:
  MotionLimiter(std::vector<double> max_velocity, std::vector<double> max_acceleration, Nanos policy_period);

  std::size_t dof() const { return max_velocity_.size(); }

  // Start at rest at q (the robot's measured position), at time `now`.
  void reset(Nanos now, std::span<const double> q);

  // A new target at `now`: the segment from the current command position to the limited
  // waypoint starts here.
  void set_target(Nanos now, std::span<const double> target);

  // The command at `now` (dof values): on the current segment, clamped to its end.
  void command_at(Nanos now, std::span<double> out) const;

  // The limited waypoint the current segment ends at.
  std::span<const double> waypoint() const { return end_; }

 private:
  std::vector<double> max_velocity_, max_acceleration_;
  Nanos period_;
  Nanos segment_start_ = 0;
  std::vector<double> start_, end_, velocity_;
};

}  // namespace omni::robot
