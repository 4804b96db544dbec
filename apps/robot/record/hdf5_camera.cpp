// Camera source "hdf5": one camera of a recorded ACT episode, frame after frame.
//
//   cameras:
//     - {name: cam_high, source: hdf5, path: episodes/episode_0.hdf5,
//        camera: cam_high,   # dataset under /observations/images (default: name)
//        loop: false}        # start again at the end instead of ending
#include <memory>
#include <string>

#include "camera/camera.h"
#include "core/config_path.h"
#include "record/episode_file.h"

namespace omni::robot {

namespace {

class Hdf5Camera final : public Camera {
 public:
  Hdf5Camera(std::string name, EpisodeReader reader, std::size_t camera, bool loop)
      : name_(std::move(name)), reader_(std::move(reader)), camera_(camera), loop_(loop) {}

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    if (next_ >= reader_.length()) {
      if (!loop_ || reader_.length() == 0) return false;
      next_ = 0;
    }
    reader_.read_bgr(camera_, next_, frame.bgr);
    ++next_;
    frame.stamp = now;
    frame.sequence = delivered_++;
    return true;
  }

 private:
  std::string name_;
  EpisodeReader reader_;
  std::size_t camera_;
  bool loop_;
  std::size_t next_ = 0;           // the next frame of the episode
  std::uint64_t delivered_ = 0;    // frames handed out (counts on across loops)
};

std::unique_ptr<Camera> open_hdf5_camera(const Params& params, const CameraContext& context) {
  const std::string name = params.string("name");
  const std::string path = resolve_config_path(context.config_dir, params.string("path"));
  const std::string dataset = params.string("camera", name);
  const bool loop = params.flag("loop", false);
  // The config key in front of the file's own message: "cameras[0].path: ep.hdf5: not an HDF5 file".
  std::unique_ptr<EpisodeReader> reader;
  try {
    reader = std::make_unique<EpisodeReader>(path);
  } catch (const ConfigError&) {
    throw;
  } catch (const Error& e) {
    params.fail("path", e.what());
  }
  std::size_t index = 0;
  try {
    index = reader->camera_index(dataset);
  } catch (const Error& e) {
    params.fail("camera", e.what());
  }
  return std::make_unique<Hdf5Camera>(name, std::move(*reader), index, loop);
}

const CameraRegistry::Registration registration{"hdf5", open_hdf5_camera};

}  // namespace

}  // namespace omni::robot
