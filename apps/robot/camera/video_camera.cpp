// "video": frames of a video file (anything OpenCV's backends decode), in order; at the end
// the source ends, or starts over with `loop: true`.
//   cameras: - {name: cam_high, source: video, path: episode0_high.mp4, loop: false}
#include <opencv2/videoio.hpp>

#include "camera/camera.h"
#include "core/config_path.h"
#include "omni/error.h"

namespace omni::robot {

namespace {

class VideoCamera final : public Camera {
 public:
  VideoCamera(const Params& params, const CameraContext& context)
      : name_(params.string("name")), path_(resolve_config_path(context.config_dir, params.string("path"))),
        loop_(params.flag("loop", false)) {
    if (!capture_.open(path_, cv::CAP_ANY)) params.fail("path", "cannot open the video file '" + path_ + "'");
  }

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (!capture_.read(frame.bgr) || frame.bgr.empty()) {
      if (!loop_) return false;
      // Reopening is the reliable rewind (seeking is not exact on every backend).
      if (!capture_.open(path_, cv::CAP_ANY) || !capture_.read(frame.bgr) || frame.bgr.empty()) {
        throw Error("camera '" + name_ + "': the video '" + path_ + "' gives no frame after rewinding");
      }
    }
    if (frame.bgr.type() != CV_8UC3) throw Error("camera '" + name_ + "': the video '" + path_ + "' does not decode to BGR");
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_, path_;
  bool loop_ = false;
  cv::VideoCapture capture_;
  std::uint64_t delivered_ = 0;
};

const CameraRegistry::Registration registration{
    "video", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
      return std::make_unique<VideoCamera>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
