#include "core/clock.h"

#include <cerrno>
#include <ctime>

namespace omni::robot {

Nanos RealtimeClock::now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNanosPerSecond + ts.tv_nsec;
}

void RealtimeClock::sleep_until(Nanos deadline) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / kNanosPerSecond);
  ts.tv_nsec = static_cast<long>(deadline % kNanosPerSecond);
  // Absolute deadlines do not drift; a signal only interrupts, so sleep again.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void SimulatedClock::sleep_until(Nanos deadline) {
  Nanos t = now_.load(std::memory_order_acquire);
  while (t < deadline && !now_.compare_exchange_weak(t, deadline, std::memory_order_acq_rel)) {
  }
}

}  // namespace omni::robot
