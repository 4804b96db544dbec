// A live camera that comes back, as the robot's limbs do: a grab that throws closes the
// source (the device is released), and later grabs reopen it from its config, paced by a
// ReconnectBackoff on the loop clock (camera keys reconnect_initial_s, default 0.5, and
// reconnect_max_s, default 5). Until it is back every grab throws, so the control loop holds
// on stale frames and counts the errors; the first grab after a reopen delivers again.
// The first open happens at construction: a camera missing at start is a startup error.
// Used by the device sources (v4l2); file sources do not reopen (a failing file stays failing).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "camera/camera.h"
#include "core/reconnect_backoff.h"

namespace omni::robot {

class ReopeningCamera final : public Camera {
 public:
  using Opener = std::function<std::unique_ptr<Camera>()>;
  // `params`: the camera's mapping (its reconnect keys are read here); `open` builds the source.
  ReopeningCamera(const Params& params, Opener open);

  std::string_view name() const override { return name_; }
  bool grab(Nanos now, Frame& frame) override;

  bool open() const { return camera_ != nullptr; }
  std::uint64_t reopens() const { return reopens_; }

 private:
  std::string name_;
  Opener open_;
  std::unique_ptr<Camera> camera_;
  ReconnectBackoff backoff_;
  std::string last_error_;
  std::uint64_t reopens_ = 0;
};

}  // namespace omni::robot
