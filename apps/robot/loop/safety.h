// The last check before a command reaches the robot. A command with a NaN/Inf, a value
// outside the joint limits (arm: radians, hand: the normalized range of its limits), or a
// change from the last sent command larger than max_step is never sent: the filter answers
// the last safe command instead (the robot holds it), and counts the reason.
//
// Limits come from robot.limbs[].limits (robot/robot.h JointLimits); nothing here clamps a
// bad command into range, because a policy that asks for the impossible should be noticed.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "robot/robot.h"

namespace omni::robot {

enum class SafetyVerdict : std::uint8_t { kSafe = 0, kNonFinite, kOutOfLimits, kStepTooLarge };
inline constexpr std::size_t kSafetyVerdicts = 4;
const char* to_string(SafetyVerdict verdict);

class SafetyFilter {
 public:
  explicit SafetyFilter(JointLimits limits);

  std::size_t dof() const { return limits_.size(); }
  const JointLimits& limits() const { return limits_; }

  // The robot's measured position becomes the last safe command (at start and after a hold).
  // A measured position outside the limits is accepted: the robot is where it is.
  void reset(std::span<const double> measured);

  // Checks `candidate`; writes what to send into `out` (the candidate when it is safe, the
  // last safe command otherwise) and remembers a safe candidate as the new last safe one.
  SafetyVerdict filter(std::span<const double> candidate, std::span<double> out);

  // Only the finiteness check (for raw policy outputs, before they enter the smoothing).
  static bool all_finite(std::span<const float> values);

  std::span<const double> last_safe() const { return last_safe_; }

  struct Counters {
    std::uint64_t checked = 0;
    std::array<std::uint64_t, kSafetyVerdicts> by_verdict{};  // index: SafetyVerdict
    // The first offending DOF and value of the most recent rejection.
    SafetyVerdict last_verdict = SafetyVerdict::kSafe;
    std::size_t last_dof = 0;
    double last_value = 0;
    std::uint64_t rejected() const { return checked - by_verdict[0]; }
  };
  const Counters& counters() const { return counters_; }
  // "2 of 300 rejected (non-finite 1, out of limits 1, step too large 0); last: dof 3 = 2.5 out of limits"
  std::string summary() const;

 private:
  SafetyVerdict verdict(std::span<const double> candidate, std::size_t& dof, double& value) const;

  JointLimits limits_;
  std::vector<double> last_safe_;
  bool has_last_safe_ = false;
  Counters counters_;
};

}  // namespace omni::robot
