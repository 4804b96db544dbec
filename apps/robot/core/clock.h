// The loop's notion of time. Every stage reads time from one Clock, so the same code runs on
// the wall clock (RealtimeClock: CLOCK_MONOTONIC, absolute-deadline sleeps) or on simulated
// time (SimulatedClock: the scheduler sets the time; nothing sleeps), which is what makes a
// run over recorded input with the simulated robot repeat bit for bit.
#pragma once

#include <atomic>
#include <cstdint>

namespace omni::robot {

// Nanoseconds on the loop's clock (CLOCK_MONOTONIC for the real one).
using Nanos = std::int64_t;

constexpr Nanos kNanosPerSecond = 1'000'000'000;
constexpr Nanos period_from_hz(double hz) { return static_cast<Nanos>(1e9 / hz + 0.5); }
constexpr double to_seconds(Nanos t) { return static_cast<double>(t) * 1e-9; }

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Nanos now() const = 0;
  // Blocks until now() >= deadline (an absolute time; returns at once if it has passed).
  virtual void sleep_until(Nanos deadline) = 0;
};

class RealtimeClock final : public Clock {
 public:
  Nanos now() const override;
  void sleep_until(Nanos deadline) override;  // clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)
};

// Time moves only when the scheduler says so (set); sleep_until just moves it forward.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(Nanos start = 0) : now_(start) {}
  Nanos now() const override { return now_.load(std::memory_order_acquire); }
  void sleep_until(Nanos deadline) override;
  void set(Nanos t) { now_.store(t, std::memory_order_release); }

 private:
  std::atomic<Nanos> now_;
};

}  // namespace omni::robot
