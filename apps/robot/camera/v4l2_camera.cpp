// "v4l2": a V4L2 device through OpenCV (the RealSense D435i colour node enumerates as one).
//   cameras: - {name: cam_high, source: v4l2, device: /dev/v4l/by-id/usb-Intel_RealSense...-video-index0,
//               width: 640, height: 480, fps: 30, fourcc: YUYV}
// OpenCV converts the YUYV frames to BGR. A device that does not open, a grab that fails or a
// frame of the wrong size throws omni::Error naming the camera and the device; after a failed
// grab the device is closed and reopened with backoff (camera/reopening_camera.h:
// reconnect_initial_s, reconnect_max_s).
#include <opencv2/videoio.hpp>

#include "camera/camera.h"
#include "camera/reopening_camera.h"
#include "omni/error.h"

namespace omni::robot {

namespace {

class V4l2Camera final : public Camera {
 public:
  V4l2Camera(const Params& params, const CameraContext&) : name_(params.string("name")), device_(params.string("device")) {
    const std::int64_t width = params.integer("width", 640), height = params.integer("height", 480);
    if (width < 16 || width > 8192) params.fail("width", "must lie in 16..8192");
    if (height < 16 || height > 8192) params.fail("height", "must lie in 16..8192");
    const double fps = params.number("fps", 30);
    if (!(fps > 0 && fps <= 1000)) params.fail("fps", "must lie in (0, 1000]");
    const std::string fourcc = params.string("fourcc", "YUYV");
    if (fourcc.size() != 4) params.fail("fourcc", "expected four characters, e.g. YUYV or MJPG");
    width_ = static_cast<int>(width);
    height_ = static_cast<int>(height);

    if (!capture_.open(device_, cv::CAP_V4L2)) {
      throw Error("camera '" + name_ + "': cannot open the V4L2 device '" + device_ +
                  "' (does it exist, and may this user read it: group 'video'?)");
    }
    capture_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]));
    capture_.set(cv::CAP_PROP_FRAME_WIDTH, width_);
    capture_.set(cv::CAP_PROP_FRAME_HEIGHT, height_);
    capture_.set(cv::CAP_PROP_FPS, fps);
    const int got_width = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    const int got_height = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (got_width != width_ || got_height != height_) {
      throw Error("camera '" + name_ + "': the V4L2 device '" + device_ + "' gives " + std::to_string(got_width) + "x" +
                  std::to_string(got_height) + ", not the configured " + std::to_string(width_) + "x" +
                  std::to_string(height_));
    }
  }

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (!capture_.read(frame.bgr) || frame.bgr.empty()) {
      throw Error("camera '" + name_ + "': grabbing a frame from the V4L2 device '" + device_ + "' failed");
    }
    if (frame.bgr.type() != CV_8UC3 || frame.bgr.cols != width_ || frame.bgr.rows != height_) {
      throw Error("camera '" + name_ + "': the V4L2 device '" + device_ + "' delivered a frame that is not " +
                  std::to_string(width_) + "x" + std::to_string(height_) + " BGR");
    }
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_, device_;
  int width_ = 640, height_ = 480;
  cv::VideoCapture capture_;
  std::uint64_t delivered_ = 0;
};

const CameraRegistry::Registration registration{
    "v4l2", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
      return std::make_unique<ReopeningCamera>(params, [params, context] { return std::make_unique<V4l2Camera>(params, context); });
    }};

}  // namespace

}  // namespace omni::robot
