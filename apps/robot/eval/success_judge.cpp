#include "eval/success_judge.h"

#include "camera/synthetic_scene.h"

namespace omni::robot {

void SuccessJudge::observe(double t, const cv::Vec3d& palm, const cv::Vec3d& object, bool held, double rest_height) {
  if (!outcome_.target && SyntheticScene::within_grasp(palm, object)) {
    outcome_.target = true;
    outcome_.target_s = t;
  }
  if (!outcome_.pick && held) {
    outcome_.pick = true;
    outcome_.pick_s = t;
  }
  const bool lifted = held && object[2] >= rest_height + lift_;
  if (!lifted) {
    lifted_since_ = -1;
    return;
  }
  if (lifted_since_ < 0) lifted_since_ = t;
  if (!outcome_.success && t - lifted_since_ >= hold_s_ - 1e-9) {
    outcome_.success = true;
    outcome_.success_s = t;
  }
}

}  // namespace omni::robot
