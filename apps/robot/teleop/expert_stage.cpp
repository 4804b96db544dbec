#include "teleop/expert_stage.h"

#include <algorithm>

namespace omni::robot {

ExpertStage::ExpertStage(const SyntheticScene& scene, std::size_t dof, const Clock& stopwatch)
    : expert_(scene), stopwatch_(stopwatch), target_(dof, 0.0) {}

void ExpertStage::act(const Observation& observation, std::span<float> chunk, ActTiming& timing) {
  const Nanos began = stopwatch_.now();
  expert_.target(observation.state, target_);
  std::transform(target_.begin(), target_.end(), chunk.begin(), [](double v) { return static_cast<float>(v); });
  timing.mask = 0;
  timing.inference = stopwatch_.now() - began;
}

}  // namespace omni::robot
