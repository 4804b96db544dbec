// The policy as the control loop's action stage: mask and pack the views (ImagePipeline),
// write the state, run the model, hand out its chunk. Both parts are the caller's, alive for
// the stage's lifetime.
#pragma once

#include "loop/action_stage.h"
#include "policy/policy.h"
#include "robot/robot.h"
#include "vision/image_pipeline.h"

namespace omni::robot {

// A ConfigError naming robot.limbs when the robot's DOF is not the model's state and action size.
void check_policy_fits_robot(const Params& robot_section, const PolicyInfo& info, const Robot& robot);

class PolicyStage final : public ActionStage {
 public:
  PolicyStage(ImagePipeline& pipeline, Policy& policy, const Clock& stopwatch);

  std::size_t chunk_size() const override;
  void reset() override;
  void act(const Observation& observation, std::span<float> chunk, ActTiming& timing) override;
  const cv::Mat* mask(std::size_t view) const override { return &pipeline_.mask(view); }
  std::span<const float> attention() const override { return policy_.spatial_attention(); }
  int attention_height() const override { return policy_.info().attention_height; }
  int attention_width() const override { return policy_.info().attention_width; }

 private:
  ImagePipeline& pipeline_;
  Policy& policy_;
  const Clock& stopwatch_;
};

}  // namespace omni::robot
