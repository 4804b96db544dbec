#include "policy/policy_stage.h"

#include <algorithm>

namespace omni::robot {

void check_policy_fits_robot(const Params& robot_section, const PolicyInfo& info, const Robot& robot) {
  if (robot.dof() != static_cast<std::size_t>(info.state_dim) || robot.dof() != static_cast<std::size_t>(info.action_dim)) {
    robot_section.fail("limbs", "the limbs have " + std::to_string(robot.dof()) + " DOF in all, the model's state_dim is " +
                                    std::to_string(info.state_dim) + " and action_dim " + std::to_string(info.action_dim));
  }
}

PolicyStage::PolicyStage(ImagePipeline& pipeline, Policy& policy, const Clock& stopwatch)
    : pipeline_(pipeline), policy_(policy), stopwatch_(stopwatch) {}

std::size_t PolicyStage::chunk_size() const { return static_cast<std::size_t>(policy_.info().chunk_size); }

void PolicyStage::reset() {
  pipeline_.reset();
  policy_.reset();
}

void PolicyStage::act(const Observation& observation, std::span<float> chunk, ActTiming& timing) {
  const Nanos t_mask = stopwatch_.now();
  pipeline_.process(observation.frames, policy_.images());
  const std::span<float> state = policy_.state();
  for (std::size_t d = 0; d < state.size(); ++d) state[d] = static_cast<float>(observation.state[d]);
  const Nanos t_infer = stopwatch_.now();
  policy_.run();
  const std::span<const float> actions = policy_.actions();
  std::copy(actions.begin(), actions.end(), chunk.begin());
  const Nanos t_done = stopwatch_.now();
  timing.mask = t_infer - t_mask;
  timing.inference = t_done - t_infer;
}

}  // namespace omni::robot
