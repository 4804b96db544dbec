#include "loop/annotation_worker.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace omni::robot {

AnnotationWorker::AnnotationWorker(Annotator& annotator, bool blocking)
    : annotator_(annotator), blocking_(blocking), thread_([this] { loop(); }) {}

AnnotationWorker::~AnnotationWorker() {
  try {
    finish();
  } catch (...) {
    // Drawing errors were already reported by finish() when the caller called it.
  }
}

bool AnnotationWorker::acquire() {
  if (blocking_) {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return !pending_ || stop_; });
    if (stop_) return false;
  } else if (busy_.load(std::memory_order_acquire)) {
    ++dropped_;
    return false;
  }
  return true;  // the worker is idle: the slot is ours until submit()
}

void AnnotationWorker::submit() {
  {
    std::lock_guard lock(mutex_);
    pending_ = true;
    busy_.store(true, std::memory_order_release);
  }
  cv_.notify_all();
  ++taken_;
}

void AnnotationWorker::loop() {
  // Lower priority than the loop threads (a per-thread nice value on Linux).
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
  std::unique_lock lock(mutex_);
  while (true) {
    cv_.wait(lock, [&] { return pending_ || stop_; });
    if (!pending_) return;  // stop, nothing left to draw
    lock.unlock();
    try {
      if (!error_) annotator_.add(slot_);
    } catch (...) {
      error_ = std::current_exception();
    }
    lock.lock();
    pending_ = false;
    busy_.store(false, std::memory_order_release);
    cv_.notify_all();
  }
}

void AnnotationWorker::finish() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

}  // namespace omni::robot
