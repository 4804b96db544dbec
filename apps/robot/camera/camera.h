// A source of frames for one view: a V4L2 device, a network stream (MJPEG over HTTP, RTSP),
// a video file, an image folder, an ACT HDF5 episode or the synthetic scene. Sources
// register by name ("v4l2", "stream", "video", "images", "hdf5", "synthetic") and are built
// from the config's cameras[i] mapping.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "camera/frame.h"
#include "core/clock.h"
#include "core/params.h"
#include "core/registry.h"

namespace omni::robot {

class SyntheticScene;  // camera/synthetic_scene.h

class Camera {
 public:
  virtual ~Camera() = default;
  // The view name ("cam_high"), matched against the model's camera_names.
  virtual std::string_view name() const = 0;
  // Takes the next frame into `frame`, reusing its buffer (no allocation once the size is
  // known), stamped with `now` unless the device gives a better stamp on the same clock.
  // Returns false when the source has ended (end of a file without loop). Throws
  // omni::Error when the device fails.
  virtual bool grab(Nanos now, Frame& frame) = 0;
};

// What a camera may need besides its own config mapping.
struct CameraContext {
  const Clock* clock = nullptr;
  // The robot's current state vector (app units, the config's state layout): the synthetic
  // scene draws the simulated hand where this state puts it. Empty for real cameras' runs.
  std::function<void(std::span<double>)> read_robot_state;
  std::size_t state_dim = 0;
  // The scene the "synthetic" sources draw (one per run, shared by its views); null when
  // the config has no scene section.
  std::shared_ptr<SyntheticScene> scene;
  std::string config_dir;  // relative paths in the config are relative to this
};

using CameraFactory = std::function<std::unique_ptr<Camera>(const Params& params, const CameraContext& context)>;
using CameraRegistry = Registry<CameraFactory>;

// Builds cameras[i] from its "source" key; the mapping also has "name".
std::unique_ptr<Camera> open_camera(const Params& params, const CameraContext& context);

}  // namespace omni::robot
