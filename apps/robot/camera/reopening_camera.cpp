#include "camera/reopening_camera.h"

#include "omni/error.h"

namespace omni::robot {

namespace {

Nanos seconds_key(const Params& params, std::string_view key, double fallback) {
  const double s = params.number(key, fallback);
  if (!(s > 0 && s <= 3600)) params.fail(key, "must be in (0, 3600] seconds");
  return static_cast<Nanos>(s * 1e9);
}

}  // namespace

ReopeningCamera::ReopeningCamera(const Params& params, Opener open)
    : name_(params.string("name")),
      open_(std::move(open)),
      backoff_(seconds_key(params, "reconnect_initial_s", 0.5), seconds_key(params, "reconnect_max_s", 5)) {
  camera_ = open_();
}

bool ReopeningCamera::grab(Nanos now, Frame& frame) {
  if (!camera_) {
    if (!backoff_.may_attempt(now)) {
      throw Error("camera '" + name_ + "' is closed after: " + last_error_ + " (next reopen in " +
                  std::to_string(backoff_.wait_left(now) / 1'000'000) + " ms)");
    }
    try {
      camera_ = open_();
    } catch (const Error& e) {
      backoff_.failed(now);
      last_error_ = e.what();
      throw;
    }
    backoff_.succeeded();
    ++reopens_;
  }
  try {
    return camera_->grab(now, frame);
  } catch (const Error& e) {
    camera_.reset();  // release the device; reopened after the backoff
    backoff_.failed(now);
    last_error_ = e.what();
    throw;
  }
}

}  // namespace omni::robot
