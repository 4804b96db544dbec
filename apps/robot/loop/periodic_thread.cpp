#include "loop/periodic_thread.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "omni/error.h"

namespace omni::robot {

PeriodicThread::PeriodicThread(Clock& clock, Nanos period, PeriodicStats& stats,
                               std::function<void(Nanos deadline)> body, int realtime_priority, std::vector<int> cpus)
    : clock_(clock),
      period_(period),
      stats_(stats),
      body_(std::move(body)),
      realtime_priority_(realtime_priority),
      cpus_(std::move(cpus)) {
  check(period_ > 0, "periodic thread '" + stats.name + "': the period must be positive");
  stats_.period = period_;
}

PeriodicThread::~PeriodicThread() { stop(); }

void PeriodicThread::start(Nanos start) {
  check(!thread_.joinable(), "periodic thread '" + stats_.name + "' started twice");
  stop_.store(false, std::memory_order_release);
  thread_ = std::thread([this, start] { loop(start); });
}

void PeriodicThread::stop() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void PeriodicThread::loop(Nanos start) {
  if (!cpus_.empty()) pin_thread(stats_.name, cpus_);
  if (realtime_priority_ > 0) make_thread_realtime(stats_.name, realtime_priority_);
  Nanos deadline = start;
  try {
    while (!stop_.load(std::memory_order_acquire)) {
      clock_.sleep_until(deadline);
      stats_.jitter.record(clock_.now() - deadline);
      body_(deadline);
      ++stats_.ticks;
      deadline += period_;
      const Nanos end = clock_.now();
      if (end > deadline) {
        ++stats_.deadline_misses;
        // Skip the deadlines already past: the next tick is the first one still ahead.
        const Nanos behind = (end - deadline) / period_ + 1;
        stats_.skipped_periods += static_cast<std::uint64_t>(behind);
        deadline += behind * period_;
      }
    }
  } catch (...) {
    error_ = std::current_exception();
    failed_.store(true, std::memory_order_release);
  }
}

bool make_thread_realtime(const std::string& name, int priority) {
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc != 0) {
    std::fprintf(stderr, "omni-robot: warning: thread '%s': SCHED_FIFO priority %d not permitted (%s); running at normal priority\n",
                 name.c_str(), priority, std::strerror(rc));
    return false;
  }
  return true;
}

bool pin_thread(const std::string& name, const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int cpu : cpus) CPU_SET(cpu, &set);
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (rc != 0) {
    std::fprintf(stderr, "omni-robot: warning: thread '%s': CPU affinity not applied (%s); running on any CPU\n",
                 name.c_str(), std::strerror(rc));
    return false;
  }
  return true;
}

bool lock_process_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::fprintf(stderr, "omni-robot: warning: mlockall not permitted (%s); memory may page\n", std::strerror(errno));
    return false;
  }
  return true;
}

}  // namespace omni::robot
