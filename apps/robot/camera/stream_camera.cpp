// "stream": a network camera through OpenCV's FFmpeg backend: an MJPEG stream over HTTP (an
// IP camera, mjpg-streamer on a Jetson, ROS web_video_server) or RTSP.
//   cameras: - {name: cam_wrist, source: stream, url: "http://192.168.1.30:8080/?action=stream",
//               width: 640, height: 480, open_timeout_s: 2, read_timeout_s: 0.5}
// A stream that does not open within open_timeout_s, a frame that does not arrive within
// read_timeout_s (a stalled camera: the capture stage waits at most that long, the loop holds
// on stale frames meanwhile) or a frame of the wrong size throws omni::Error naming the camera
// and the URL; the stream is then closed and reopened with backoff like a V4L2 device
// (camera/reopening_camera.h: reconnect_initial_s, reconnect_max_s).
#include <opencv2/videoio.hpp>

#include <vector>

#include "camera/camera.h"
#include "camera/reopening_camera.h"
#include "omni/error.h"

namespace omni::robot {

namespace {

int milliseconds_key(const Params& params, std::string_view key, double fallback) {
  const double s = params.number(key, fallback);
  if (!(s > 0 && s <= 60)) params.fail(key, "must be in (0, 60] seconds");
  return static_cast<int>(s * 1000 + 0.5);
}

class StreamCamera final : public Camera {
 public:
  StreamCamera(const Params& params, const CameraContext&) : name_(params.string("name")), url_(params.string("url")) {
    const std::int64_t width = params.integer("width", 640), height = params.integer("height", 480);
    if (width < 16 || width > 8192) params.fail("width", "must lie in 16..8192");
    if (height < 16 || height > 8192) params.fail("height", "must lie in 16..8192");
    width_ = static_cast<int>(width);
    height_ = static_cast<int>(height);
    const std::vector<int> timeouts = {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, milliseconds_key(params, "open_timeout_s", 2),
                                       cv::CAP_PROP_READ_TIMEOUT_MSEC, milliseconds_key(params, "read_timeout_s", 0.5)};
    if (!capture_.open(url_, cv::CAP_FFMPEG, timeouts)) {
      throw Error("camera '" + name_ + "': cannot open the stream '" + url_ + "'");
    }
  }

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (!capture_.read(frame.bgr) || frame.bgr.empty()) {
      throw Error("camera '" + name_ + "': no frame from the stream '" + url_ + "' (closed, or stalled past read_timeout_s)");
    }
    if (frame.bgr.type() != CV_8UC3 || frame.bgr.cols != width_ || frame.bgr.rows != height_) {
      throw Error("camera '" + name_ + "': the stream '" + url_ + "' delivered a frame that is not " + std::to_string(width_) +
                  "x" + std::to_string(height_) + " BGR");
    }
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_, url_;
  int width_ = 640, height_ = 480;
  cv::VideoCapture capture_;
  std::uint64_t delivered_ = 0;
};

const CameraRegistry::Registration registration{
    "stream", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
      return std::make_unique<ReopeningCamera>(params, [params, context] { return std::make_unique<StreamCamera>(params, context); });
    }};

}  // namespace

}  // namespace omni::robot
