// The simulated arm and hand ("sim_arm", "sim_hand"): each DOF is a first-order position
// tracker, dx/dt = (target - x) / time_constant with |dx/dt| <= max_velocity, integrated in
// closed form on the loop's clock whenever the limb is read or commanded (so on the
// simulated clock a run repeats bit for bit). Faults can be injected for tests and demos.
//
//   robot:
//     limbs:
//       - driver: sim_arm          # or sim_hand (same model; the hand's units are 0..1)
//         name: right_arm
//         dof: 7                   # default 7 (sim_arm) / 6 (sim_hand)
//         initial: [0, ...]        # start position, dof values (default: all 0)
//         time_constant_s: 0.05    # first-order lag of the position tracker
//         max_velocity: 3.0        # units/s, the simulated motors' own limit
//         link_loss_at_s: 4.0      # optional: from this time (s after the first connect)
//                                  #   read/command/connect throw LinkError ...
//         link_restore_at_s: 5.0   #   ... until this time (default: never)
//         stall_at_s: 6.0          # optional: the device stops replying for good (LinkError)
//         limits: {...}            # robot/robot.h
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "robot/limb.h"

namespace omni::robot {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

class SimLimb final : public Limb {
 public:
  SimLimb(const Params& params, const LimbContext& context, LimbPart part)
      : name_(params.string("name")), part_(part), clock_(context.clock) {
    const std::size_t default_dof = part == LimbPart::kArm ? 7 : 6;
    check(clock_ != nullptr, "sim limb '" + name_ + "': no clock");
    const std::int64_t dof = params.integer("dof", static_cast<std::int64_t>(default_dof));
    if (dof < 1 || dof > 64) params.fail("dof", "must be from 1 to 64");
    dof_ = static_cast<std::size_t>(dof);
    position_ = params.numbers("initial", std::vector<double>(dof_, 0.0));
    if (position_.size() != dof_) {
      params.fail("initial", "has " + std::to_string(position_.size()) + " values, the limb has " + std::to_string(dof_) + " DOF");
    }
    for (double v : position_) {
      if (!std::isfinite(v)) params.fail("initial", "must be finite numbers");
    }
    target_ = position_;
    time_constant_ = params.number("time_constant_s", 0.05);
    if (!(time_constant_ > 0) || time_constant_ > 100) params.fail("time_constant_s", "must be in (0, 100]");
    max_velocity_ = params.number("max_velocity", 3.0);
    if (!(max_velocity_ > 0) || !std::isfinite(max_velocity_)) params.fail("max_velocity", "must be a positive number");
    link_loss_at_ = fault_time(params, "link_loss_at_s");
    link_restore_at_ = fault_time(params, "link_restore_at_s");
    stall_at_ = fault_time(params, "stall_at_s");
    if (link_restore_at_ <= link_loss_at_ && link_restore_at_ != kNever) {
      params.fail("link_restore_at_s", "must be after link_loss_at_s");
    }
  }

  std::string_view name() const override { return name_; }
  std::size_t dof() const override { return dof_; }
  LimbKind kind() const override { return {part_, true}; }

  void connect() override {
    const double t = elapsed();
    if (link_lost(t)) throw LinkError(name_ + ": connection refused (simulated link loss)");
    connected_ = true;
  }

  void read(std::span<double> q) override {
    advance();
    check_link("read");
    std::copy(position_.begin(), position_.end(), q.begin());
  }

  void command(std::span<const double> q) override {
    advance();
    check_link("command");
    std::copy(q.begin(), q.end(), target_.begin());
  }

  void hold() noexcept override {
    advance();
    target_ = position_;  // same size: no allocation
  }

  void close() noexcept override { connected_ = false; }

 private:
  static double fault_time(const Params& params, std::string_view key) {
    const double t = params.number(key, kNever);
    if (std::isnan(t) || t < 0) params.fail(key, "must be a time >= 0 in seconds");
    return t;
  }

  // Seconds since this limb's first connect/read/command: fault times count from the run's start.
  double elapsed() {
    const Nanos now = clock_->now();
    if (!started_) {
      started_ = true;
      start_ = now;
      last_ = now;
    }
    return to_seconds(now - start_);
  }

  bool link_lost(double t) const { return (t >= link_loss_at_ && t < link_restore_at_) || t >= stall_at_; }

  void check_link(const char* what) {
    const double t = elapsed();
    if (t >= stall_at_) throw LinkError(name_ + ": " + what + " timed out (simulated stall)");
    if (link_lost(t)) connected_ = false;
    if (!connected_) throw LinkError(name_ + ": " + what + " failed: link lost (simulated)");
  }

  // Closed-form step of the first-order tracker from the last update to now. A stalled or
  // disconnected limb keeps moving to its last target: the motors do not know.
  void advance() {
    elapsed();
    const Nanos now = clock_->now();
    if (now <= last_) return;
    const double dt = to_seconds(now - last_);
    last_ = now;
    const double decay = 1.0 - std::exp(-dt / time_constant_);
    const double max_step = max_velocity_ * dt;
    for (std::size_t d = 0; d < dof_; ++d) {
      position_[d] += std::clamp((target_[d] - position_[d]) * decay, -max_step, max_step);
    }
  }

  std::string name_;
  LimbPart part_;
  const Clock* clock_;
  std::size_t dof_ = 0;
  std::vector<double> position_, target_;
  double time_constant_ = 0.05, max_velocity_ = 3.0;
  double link_loss_at_ = kNever, link_restore_at_ = kNever, stall_at_ = kNever;
  bool connected_ = false;
  bool started_ = false;
  Nanos start_ = 0, last_ = 0;
};

const LimbRegistry::Registration sim_arm{"sim_arm", [](const Params& params, const LimbContext& context) {
                                           return std::unique_ptr<Limb>(new SimLimb(params, context, LimbPart::kArm));
                                         }};
const LimbRegistry::Registration sim_hand{"sim_hand", [](const Params& params, const LimbContext& context) {
                                            return std::unique_ptr<Limb>(new SimLimb(params, context, LimbPart::kHand));
                                          }};

}  // namespace
}  // namespace omni::robot
