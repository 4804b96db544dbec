#include "teleop/scripted_expert.h"

#include <algorithm>
#include <cmath>

#include "omni/error.h"

namespace omni::robot {

void ScriptedExpert::target(std::span<const double> q, std::span<double> target) const {
  constexpr std::size_t kArm = SyntheticScene::kArmJoints, kState = SyntheticScene::kStateDim;
  check(q.size() >= kState && target.size() >= q.size(),
        "scripted expert: the state and target need " + std::to_string(kState) + " values (arm 7 + hand 6)");
  for (std::size_t i = kState; i < target.size(); ++i) target[i] = q[i];

  const cv::Vec3d palm = SyntheticScene::hand_position_for(q);
  double closure = 0;
  for (std::size_t i = 0; i < 5; ++i) closure += std::clamp(q[kArm + i], 0.0, 1.0);
  closure /= 5;
  const cv::Vec3d g = scene_.object_position() + cv::Vec3d(0, -0.04, 0.03);
  const double to_grasp = cv::norm(g - palm);

  cv::Vec3d goal = palm;
  bool close = false;
  if (scene_.object_held()) {
    goal = {palm[0], palm[1], kLiftHeight};
    close = true;
  } else if (closure > 0.25 && to_grasp > kMissRadius) {
    close = false;  // missed: open where it is
  } else if (closure > 0.25 || to_grasp < kCloseRadius) {
    goal = g;
    close = true;
  } else {
    const double e_xy = std::hypot(g[0] - palm[0], g[1] - palm[1]);
    goal = g + cv::Vec3d(0, 0, std::clamp(2 * (e_xy - 0.01), 0.0, 0.10));
  }
  const cv::Vec3d step = goal - palm;
  const double length = cv::norm(step), reach = kSpeed * kLead;
  const cv::Vec3d aim = length > reach ? palm + step * (reach / length) : goal;
  SyntheticScene::joints_for(aim, target);
  for (std::size_t i = 0; i < SyntheticScene::kHandDof; ++i) target[kArm + i] = close ? 1.0 : 0.0;
}

}  // namespace omni::robot
