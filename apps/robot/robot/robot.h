// The robot as the app sees it: limbs concatenated in the config's order into one state /
// command vector (default 13-D: right arm 7 + Inspire hand 6), with per-DOF limits.
//
//   robot:
//     limbs:
//       - {driver: sim_arm, name: right_arm, dof: 7, limits: {lower: [...], upper: [...],
//          max_step: 0.05, max_velocity: 1.0, max_acceleration: 4.0}}
//       - {driver: sim_hand, name: right_hand, dof: 6, limits: {...}}
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "robot/limb.h"

namespace omni::robot {

// Per DOF, app units. max_step bounds one command's change; velocity/acceleration bound the
// smoothed trajectory (units/s, units/s^2).
struct JointLimits {
  std::vector<double> lower, upper, max_step, max_velocity, max_acceleration;
  std::size_t size() const { return lower.size(); }
};

class Robot {
 public:
  Robot(std::vector<std::unique_ptr<Limb>> limbs, JointLimits limits);

  std::size_t dof() const { return dof_; }
  const JointLimits& limits() const { return limits_; }
  std::size_t num_limbs() const { return limbs_.size(); }
  Limb& limb(std::size_t i) { return *limbs_[i]; }
  // Per DOF: does it belong to a hand (LimbKind)? And: is every limb simulated?
  std::vector<bool> hand_dofs() const;
  bool simulated() const;

  // Each over all limbs, in order; q has dof() values. LinkError from any limb propagates
  // (read/command stop at the failing limb).
  void connect();
  void read(std::span<double> q);
  void command(std::span<const double> q);
  void hold() noexcept;
  void close() noexcept;

 private:
  std::vector<std::unique_ptr<Limb>> limbs_;
  JointLimits limits_;
  std::size_t dof_ = 0;
};

// From the config's robot section: every robot.limbs[i] through the LimbRegistry (key
// "driver"), its "limits" mapping (lower/upper required; max_step, max_velocity,
// max_acceleration a number or a list of dof numbers). ConfigError names the key.
std::unique_ptr<Robot> make_robot(const Params& robot, const LimbContext& context);

}  // namespace omni::robot
