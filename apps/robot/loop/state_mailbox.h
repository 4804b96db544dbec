// The newest value of a small vector shared between loop threads (the robot's measured
// state, written by the command thread, read by the capture thread for the synthetic scene
// and the observation; the last sent command, read by the annotation hand-off). Only the
// command thread talks to the robot, so drivers never see two threads.
#pragma once

#include <algorithm>
#include <cstddef>
#include <mutex>
#include <span>
#include <vector>

namespace omni::robot {

class StateMailbox {
 public:
  explicit StateMailbox(std::size_t size) : values_(size, 0.0) {}
  std::size_t size() const { return values_.size(); }

  void write(std::span<const double> values) {
    std::lock_guard lock(mutex_);  // held for a copy of a few doubles; never allocates
    std::copy_n(values.begin(), std::min(values.size(), values_.size()), values_.begin());
  }
  void read(std::span<double> out) const {
    std::lock_guard lock(mutex_);
    std::copy_n(values_.begin(), std::min(out.size(), values_.size()), out.begin());
  }

 private:
  mutable std::mutex mutex_;
  std::vector<double> values_;
};

}  // namespace omni::robot
