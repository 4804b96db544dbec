// The scripted teleoperator as the control loop's action stage: one action per tick (a
// chunk of one), the expert's target for the observed state. `record` runs it through the
// same command stage (ensembling, limits, safety) as the policy.
#pragma once

#include <vector>

#include "loop/action_stage.h"
#include "teleop/scripted_expert.h"

namespace omni::robot {

class ExpertStage final : public ActionStage {
 public:
  ExpertStage(const SyntheticScene& scene, std::size_t dof, const Clock& stopwatch);

  std::size_t chunk_size() const override { return 1; }
  void reset() override {}
  void act(const Observation& observation, std::span<float> chunk, ActTiming& timing) override;
  // The last target (dof values, app units): the action a recording stores.
  std::span<const double> last_target() const { return target_; }

 private:
  ScriptedExpert expert_;
  const Clock& stopwatch_;
  std::vector<double> target_;
};

}  // namespace omni::robot
