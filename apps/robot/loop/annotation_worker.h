// Hands copies of the policy's ticks to the Annotator on a low-priority thread, so drawing
// never delays a deadline. One slot: a tick offered while the worker is still drawing the
// previous one is dropped and counted (offer() never waits), except in blocking mode (the
// simulated clock, where no deadline exists and every tick should reach the video).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>

#include "viz/annotator.h"

namespace omni::robot {

class AnnotationWorker {
 public:
  AnnotationWorker(Annotator& annotator, bool blocking);
  ~AnnotationWorker();  // finishes the pending tick and joins
  AnnotationWorker(const AnnotationWorker&) = delete;
  AnnotationWorker& operator=(const AnnotationWorker&) = delete;

  // If the worker is idle: fill(slot) copies the tick into the worker's slot (reusing its
  // buffers) and the worker draws it. Otherwise the tick is dropped. Returns whether taken.
  // (A template, so the caller's lambda is never wrapped in an allocating std::function.)
  template <typename Fill>
  bool offer(Fill&& fill) {
    if (!acquire()) return false;
    fill(slot_);
    submit();
    return true;
  }
  // Waits for the pending tick, stops the thread; rethrows what Annotator::add threw.
  void finish();

  std::uint64_t taken() const { return taken_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  bool acquire();  // true when the slot is ours (the worker is idle)
  void submit();   // hands the filled slot to the worker
  void loop();

  Annotator& annotator_;
  bool blocking_;
  AnnotatedTick slot_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;  // guarded by mutex_
  bool stop_ = false;     // guarded by mutex_
  std::atomic<bool> busy_{false};
  std::uint64_t taken_ = 0, dropped_ = 0;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace omni::robot
