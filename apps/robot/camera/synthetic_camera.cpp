// "synthetic": one view of the shared SyntheticScene, drawn where the robot's current state
// puts the hand.
//   cameras: - {name: cam_high, source: synthetic, viewpoint: head, width: 640, height: 480}
// Each grab reads the robot state and steps the scene with it before drawing; step() is
// idempotent, so N views of one tick step it once in effect, whatever their count or order.
#include "camera/camera.h"
#include "camera/synthetic_scene.h"

namespace omni::robot {

namespace {

class SyntheticCamera final : public Camera {
 public:
  SyntheticCamera(const Params& params, const CameraContext& context)
      : name_(params.string("name")), scene_(context.scene), read_state_(context.read_robot_state) {
    if (!scene_) params.fail("source", "'synthetic' needs the config's scene section");
    view_ = parse_viewpoint(params, "viewpoint");
    const cv::Size fallback = scene_->default_size();
    const std::int64_t width = params.integer("width", fallback.width), height = params.integer("height", fallback.height);
    if (width < 16 || width > 8192) params.fail("width", "must lie in 16..8192");
    if (height < 16 || height > 8192) params.fail("height", "must lie in 16..8192");
    size_ = cv::Size(static_cast<int>(width), static_cast<int>(height));
    if (read_state_) {
      if (context.state_dim < SyntheticScene::kStateDim) {
        params.fail("source", "the synthetic scene needs a robot state of at least " +
                                  std::to_string(SyntheticScene::kStateDim) + " values (7 arm joints, 6 hand DOF), the robot has " +
                                  std::to_string(context.state_dim));
      }
      state_.resize(context.state_dim);
    }
  }

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (read_state_) {
      read_state_(state_);
      scene_->step(state_);
    }
    scene_->render(view_, size_, frame.bgr);
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_;
  std::shared_ptr<SyntheticScene> scene_;
  std::function<void(std::span<double>)> read_state_;
  Viewpoint view_ = Viewpoint::kHead;
  cv::Size size_;
  std::vector<double> state_;
  std::uint64_t delivered_ = 0;
};

const CameraRegistry::Registration registration{
    "synthetic", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
      return std::make_unique<SyntheticCamera>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
