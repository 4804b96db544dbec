#include "camera/camera.h"

namespace omni::robot {

std::unique_ptr<Camera> open_camera(const Params& params, const CameraContext& context) {
  const CameraFactory& factory = CameraRegistry::instance().find(params, "source");
  std::unique_ptr<Camera> camera = factory(params, context);
  params.reject_unknown();
  return camera;
}

}  // namespace omni::robot
