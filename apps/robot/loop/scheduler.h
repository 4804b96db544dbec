// Who calls the stages of a run, and when. A run is a set of periodic stages (the control
// loop's capture, action and command stages, plus whatever a mode adds: the eval's success
// judge) and a start step; the schedulers run any such set.
//
// Realtime (loop.clock: realtime): one periodic thread per stage on the wall clock with
// absolute deadlines, handing data on through the loop's SPSC queues. The actions then
// depend on how long each stage took: the same input gives the same actions only up to
// timing.
//
// Simulated (loop.clock: simulated): one thread walks the stages' schedules in deadline
// order on a SimulatedClock (at equal deadlines: in the order the stages are listed), sets
// the clock to each deadline and calls the stage; nothing sleeps and computing takes no
// simulated time. Every decision (staleness, the policy step, the limiter, the simulated
// limbs' motion) reads that clock, so the same config + the same input + the simulated robot
// give the same commands, bit for bit, at whatever speed the host runs.
#pragma once

#include <functional>
#include <vector>

#include "core/clock.h"
#include "loop/metrics.h"

namespace omni::robot {

struct ScheduledStage {
  Nanos start = 0;   // first deadline (absolute, on the run's clock)
  Nanos period = 0;
  PeriodicStats* stats = nullptr;  // ticks, jitter, misses (realtime)
  std::function<void(Nanos deadline)> tick;
  // How far below the run's realtime_priority this stage's thread runs (0: at it). The
  // control loop: command 0, capture 1, action (the policy, whose runtime worker threads
  // inherit its priority) 2, so the command stream preempts an inference.
  int priority_below = 0;
  std::vector<int> cpus;  // the CPUs the stage's thread may run on (realtime; empty: any)
};

struct Schedule {
  // Connects what the stages drive and returns their schedule, given the run's origin t0.
  std::function<std::vector<ScheduledStage>(Nanos t0)> start;
  int realtime_priority = 0;  // SCHED_FIFO of the highest stage thread (0: normal scheduling)
  bool lock_memory = false;
};

// The SCHED_FIFO priority of a stage's thread: the run's minus the stage's offset, at least 1
// (0 when the run asks for none).
int stage_priority(const Schedule& run, const ScheduledStage& stage);

struct RunLimits {
  Nanos duration = 0;                 // run time; 0: until stopped
  std::function<bool()> should_stop;  // polled between ticks (SIGINT/SIGTERM, end of input, a trial's end)
  std::function<void(Nanos elapsed)> progress;  // about once per second of run time (may be empty)
};

// Both stop at the limit; neither holds or closes anything (the caller does, also after an
// exception, which they rethrow).
void run_simulated(const Schedule& run, SimulatedClock& clock, const RunLimits& limits);
void run_realtime(const Schedule& run, Clock& clock, const RunLimits& limits);

}  // namespace omni::robot
