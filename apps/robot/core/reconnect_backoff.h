// When a lost device link may be tried again: exponential backoff between connection
// attempts (initial, doubling, capped), reset by a success. It only answers "may I try now";
// it never sleeps, so the app's loop keeps its period while a device is away.
#pragma once

#include <algorithm>
#include <cstdint>

#include "core/clock.h"

namespace omni::robot {

class ReconnectBackoff {
 public:
  ReconnectBackoff(Nanos initial, Nanos max) : initial_(initial), max_(std::max(initial, max)), delay_(initial) {}

  bool may_attempt(Nanos now) const { return failures_ == 0 || now >= next_attempt_; }
  Nanos wait_left(Nanos now) const { return may_attempt(now) ? 0 : next_attempt_ - now; }
  int failures() const { return failures_; }

  void failed(Nanos now) {
    next_attempt_ = now + delay_;
    delay_ = std::min(max_, delay_ * 2);
    ++failures_;
  }
  void succeeded() {
    delay_ = initial_;
    failures_ = 0;
  }

 private:
  Nanos initial_, max_, delay_;
  Nanos next_attempt_ = 0;
  int failures_ = 0;
};

}  // namespace omni::robot
