// Who calls the control loop's stages, and when.
//
// Realtime (loop.clock: realtime): three periodic threads on the wall clock with absolute
// deadlines, capture at camera_hz, policy at policy_hz, command at command_hz, handing data
// on through the loop's SPSC queues. The actions then depend on how long each stage took:
// the same input gives the same actions only up to timing.
//
// Simulated (loop.clock: simulated): one thread walks the same three schedules in deadline
// order on a SimulatedClock (at equal deadlines: capture, then policy, then command), sets
// the clock to each deadline and calls the stage; nothing sleeps and computing takes no
// simulated time. Every decision (staleness, the policy step, the limiter, the simulated
// limbs' motion) reads that clock, so the same config + the same recorded input + the
// simulated robot give the same commands, bit for bit, at whatever speed the host runs.
#pragma once

#include <functional>

#include "core/clock.h"
#include "loop/control_loop.h"

namespace omni::robot {

struct RunLimits {
  Nanos duration = 0;                 // loop time to run; 0: until stopped or the input ends
  std::function<bool()> should_stop;  // polled between ticks (SIGINT/SIGTERM)
  std::function<void(Nanos elapsed)> progress;  // about once per second of loop time (may be empty)
};

// Both call loop.start() and stop at the limit; neither calls loop.finish() (the caller
// holds and closes, also after an exception, which they rethrow).
void run_simulated(ControlLoop& loop, SimulatedClock& clock, const RunLimits& limits);
void run_realtime(ControlLoop& loop, Clock& clock, const RunLimits& limits);

}  // namespace omni::robot
