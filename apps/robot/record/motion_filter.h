// The paper's frame filter for recording (Sec. III-A): a frame is kept only when the robot's
// motion energy  E = ||dq_arm||^2 + ||dtheta_hand||^2  exceeds a threshold (0.1).
//
// Which difference: dq is taken against the LAST KEPT frame, not the previous frame. Both
// drop a robot that stands still, but against the previous frame a slow, steady motion
// would never reach the threshold and would be lost entirely, while against the last kept
// frame it accumulates and is sampled every time it has moved "enough". (When every frame
// is kept the two rules are the same.) The first frame of an episode is always kept.
//
// Units: the paper's threshold of 0.1 is only plausible in degrees (its Realman arm reports
// joint angles in degrees): in radians, 0.1 rad^2 within one 33 ms frame would need about
// 9.5 rad/s, so a real demonstration would keep nothing; in degrees it is about 0.32 deg of
// joint motion, i.e. a robot moving faster than ~10 deg/s keeps every frame at 30 Hz. So by
// default (units: degrees) arm joints (app unit: rad) count in degrees and hand DOF (app
// unit: 0 open .. 1 closed) in percent of their travel, which is close to degrees of finger
// travel on the Inspire hand (its fingers sweep roughly 100-160 deg). `app` units use the
// app's own units (rad and 0..1) unscaled.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace omni::robot {

class MotionEnergyFilter {
 public:
  // scale[d] multiplies DOF d's difference before squaring (see motion_energy_scale).
  MotionEnergyFilter(std::vector<double> scale, double threshold)
      : scale_(std::move(scale)), threshold_(threshold), reference_(scale_.size(), 0.0) {}

  double threshold() const { return threshold_; }

  // E of `q` against the last kept state (infinite before the first kept frame).
  double energy(std::span<const double> q) const {
    if (!has_reference_) return std::numeric_limits<double>::infinity();
    double e = 0;
    for (std::size_t d = 0; d < scale_.size() && d < q.size(); ++d) {
      const double dq = (q[d] - reference_[d]) * scale_[d];
      e += dq * dq;
    }
    return e;
  }

  // True when the frame with state `q` is to be kept (then `q` becomes the reference).
  bool keep(std::span<const double> q) {
    if (!(energy(q) > threshold_)) return false;
    for (std::size_t d = 0; d < reference_.size() && d < q.size(); ++d) reference_[d] = q[d];
    has_reference_ = true;
    return true;
  }

  // A new episode: its first frame is kept.
  void reset() { has_reference_ = false; }

 private:
  std::vector<double> scale_;
  double threshold_;
  std::vector<double> reference_;
  bool has_reference_ = false;
};

enum class MotionUnits { kDegrees, kApp };

// The per-DOF scale for a robot whose DOF d is a hand DOF when is_hand[d].
inline std::vector<double> motion_energy_scale(const std::vector<bool>& is_hand, MotionUnits units) {
  constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;
  constexpr double kPercent = 100.0;
  std::vector<double> scale(is_hand.size(), 1.0);
  if (units == MotionUnits::kDegrees) {
    for (std::size_t d = 0; d < is_hand.size(); ++d) scale[d] = is_hand[d] ? kPercent : kDegreesPerRadian;
  }
  return scale;
}

}  // namespace omni::robot
