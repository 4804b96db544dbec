#include "loop/motion_limiter.h"

#include <algorithm>

#include "omni/error.h"

namespace omni::robot {

MotionLimiter::MotionLimiter(std::vector<double> max_velocity, std::vector<double> max_acceleration,
                             Nanos policy_period)
    : max_velocity_(std::move(max_velocity)),
      max_acceleration_(std::move(max_acceleration)),
      period_(policy_period),
      start_(max_velocity_.size(), 0.0),
      end_(max_velocity_.size(), 0.0),
      velocity_(max_velocity_.size(), 0.0) {
  check(max_acceleration_.size() == max_velocity_.size(), "motion limiter: velocity and acceleration limits differ in size");
  check(period_ > 0, "motion limiter: the policy period must be positive");
}

void MotionLimiter::reset(Nanos now, std::span<const double> q) {
  // (On the loop's path: no check() here, its message string would allocate on every call.)
  if (q.size() != dof()) throw Error("motion limiter: reset with the wrong size");
  segment_start_ = now;
  std::copy(q.begin(), q.end(), start_.begin());
  std::copy(q.begin(), q.end(), end_.begin());
  std::fill(velocity_.begin(), velocity_.end(), 0.0);
}

void MotionLimiter::set_target(Nanos now, std::span<const double> target) {
  if (target.size() != dof()) throw Error("motion limiter: target with the wrong size");
  command_at(now, start_);
  segment_start_ = now;
  const double dt = to_seconds(period_);
  for (std::size_t d = 0; d < dof(); ++d) {
    const double wanted = (target[d] - start_[d]) / dt;
    const double dv = max_acceleration_[d] * dt;
    const double v = std::clamp(std::clamp(wanted, velocity_[d] - dv, velocity_[d] + dv), -max_velocity_[d],
                                max_velocity_[d]);
    velocity_[d] = v;
    end_[d] = start_[d] + v * dt;
  }
}

void MotionLimiter::command_at(Nanos now, std::span<double> out) const {
  const double alpha = std::clamp(static_cast<double>(now - segment_start_) / static_cast<double>(period_), 0.0, 1.0);
  for (std::size_t d = 0; d < dof(); ++d) out[d] = start_[d] + alpha * (end_[d] - start_[d]);
}

}  // namespace omni::robot
