#include "robot/robot.h"

#include <utility>

namespace omni::robot {

namespace {

// A per-DOF list, or one number for every DOF.
std::vector<double> per_dof(const Params& limits, std::string_view key, std::size_t dof, double fallback) {
  if (!limits.has(key)) {
    limits.number(key, fallback);  // marks it read
    return std::vector<double>(dof, fallback);
  }
  std::vector<double> values;
  try {
    values = std::vector<double>(dof, limits.number(key));
  } catch (const ConfigError&) {
    values = limits.numbers(key);
  }
  if (values.size() != dof) {
    limits.fail(key, "has " + std::to_string(values.size()) + " values, the limb has " + std::to_string(dof) + " DOF");
  }
  for (double v : values) {
    if (!(v > 0)) limits.fail(key, "must be positive");
  }
  return values;
}

void append(std::vector<double>& to, const std::vector<double>& from) { to.insert(to.end(), from.begin(), from.end()); }

}  // namespace

Robot::Robot(std::vector<std::unique_ptr<Limb>> limbs, JointLimits limits)
    : limbs_(std::move(limbs)), limits_(std::move(limits)) {
  for (const auto& limb : limbs_) dof_ += limb->dof();
  check(limits_.size() == dof_ && limits_.upper.size() == dof_ && limits_.max_step.size() == dof_ &&
            limits_.max_velocity.size() == dof_ && limits_.max_acceleration.size() == dof_,
        "robot: limits do not cover every DOF");
}

std::vector<bool> Robot::hand_dofs() const {
  std::vector<bool> hand;
  for (const auto& limb : limbs_) hand.insert(hand.end(), limb->dof(), limb->kind().part == LimbPart::kHand);
  return hand;
}

bool Robot::simulated() const {
  for (const auto& limb : limbs_) {
    if (!limb->kind().simulated) return false;
  }
  return true;
}

void Robot::connect() {
  for (auto& limb : limbs_) limb->connect();
}

void Robot::read(std::span<double> q) {
  std::size_t offset = 0;
  for (auto& limb : limbs_) {
    limb->read(q.subspan(offset, limb->dof()));
    offset += limb->dof();
  }
}

void Robot::command(std::span<const double> q) {
  std::size_t offset = 0;
  for (auto& limb : limbs_) {
    limb->command(q.subspan(offset, limb->dof()));
    offset += limb->dof();
  }
}

void Robot::hold() noexcept {
  for (auto& limb : limbs_) limb->hold();
}

void Robot::close() noexcept {
  for (auto& limb : limbs_) limb->close();
}

std::unique_ptr<Robot> make_robot(const Params& robot, const LimbContext& context) {
  std::vector<std::unique_ptr<Limb>> limbs;
  JointLimits all;
  const std::vector<Params> specs = robot.list("limbs");
  if (specs.empty()) robot.fail("limbs", "missing (list the robot's arms and hands)");
  for (const Params& spec : specs) {
    std::unique_ptr<Limb> limb = LimbRegistry::instance().find(spec, "driver")(spec, context);
    const std::size_t dof = limb->dof();
    const Params limits = spec.child("limits");
    const std::vector<double> lower = limits.numbers("lower"), upper = limits.numbers("upper");
    if (lower.size() != dof) limits.fail("lower", "has " + std::to_string(lower.size()) + " values, the limb has " + std::to_string(dof) + " DOF");
    if (upper.size() != dof) limits.fail("upper", "has " + std::to_string(upper.size()) + " values, the limb has " + std::to_string(dof) + " DOF");
    for (std::size_t i = 0; i < dof; ++i) {
      if (!(lower[i] < upper[i])) limits.fail("lower", "element " + std::to_string(i) + " is not below upper");
    }
    append(all.lower, lower);
    append(all.upper, upper);
    append(all.max_step, per_dof(limits, "max_step", dof, 0.05));
    append(all.max_velocity, per_dof(limits, "max_velocity", dof, 1.0));
    append(all.max_acceleration, per_dof(limits, "max_acceleration", dof, 4.0));
    limits.reject_unknown();
    spec.reject_unknown();
    limbs.push_back(std::move(limb));
  }
  return std::make_unique<Robot>(std::move(limbs), std::move(all));
}

}  // namespace omni::robot
