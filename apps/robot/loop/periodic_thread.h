// A thread that runs one stage on absolute deadlines: start, start + period, start + 2
// period, ... (Clock::sleep_until: clock_nanosleep with TIMER_ABSTIME on the real clock, so
// the schedule never drifts). Each wake-up's lateness is the period jitter; a body that ends
// after the next deadline is a deadline miss, and the deadlines it overran are skipped (the
// stage does not run a burst of late ticks to catch up).
//
// Optional realtime scheduling (loop.realtime_priority: N > 0): the thread asks for
// SCHED_FIFO at priority N; without the permission (CAP_SYS_NICE / rtprio limit) it prints a
// warning once and runs at normal priority. mlockall is the scheduler's job (process-wide).
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "loop/metrics.h"

namespace omni::robot {

class PeriodicThread {
 public:
  // body(deadline) runs once per period. stats.period is set from `period`.
  PeriodicThread(Clock& clock, Nanos period, PeriodicStats& stats, std::function<void(Nanos deadline)> body,
                 int realtime_priority = 0, std::vector<int> cpus = {});
  ~PeriodicThread();  // stops and joins
  PeriodicThread(const PeriodicThread&) = delete;
  PeriodicThread& operator=(const PeriodicThread&) = delete;

  // First deadline at `start` (an absolute time on the clock).
  void start(Nanos start);
  // Asks the thread to stop after its current tick and joins it.
  void stop();
  // The exception the body threw (the thread stops on one), or null.
  std::exception_ptr error() const { return error_; }
  bool failed() const { return failed_.load(std::memory_order_acquire); }

 private:
  void loop(Nanos start);

  Clock& clock_;
  Nanos period_;
  PeriodicStats& stats_;
  std::function<void(Nanos)> body_;
  int realtime_priority_;
  std::vector<int> cpus_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
  std::thread thread_;
};

// SCHED_FIFO at `priority` for the calling thread; false (and a warning on stderr naming the
// thread) when not permitted.
bool make_thread_realtime(const std::string& name, int priority);
// Restricts the calling thread to `cpus`; false (and a warning naming the thread) when the
// system refuses (a CPU outside the process's cpuset).
bool pin_thread(const std::string& name, const std::vector<int>& cpus);
// mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loops; false + a warning when
// not permitted.
bool lock_process_memory();

}  // namespace omni::robot
