#include "loop/scheduler.h"

#include <algorithm>
#include <exception>

#include "loop/periodic_thread.h"

namespace omni::robot {

namespace {

bool stop_now(const RunLimits& limits) { return limits.should_stop && limits.should_stop(); }

}  // namespace

void run_simulated(ControlLoop& loop, SimulatedClock& clock, const RunLimits& limits) {
  const LoopSettings& s = loop.settings();
  const Nanos t0 = clock.now();
  loop.start(t0);
  LoopMetrics& m = loop.metrics();
  Nanos next_capture = loop.capture_start(), next_policy = loop.policy_start(), next_command = loop.command_start();
  Nanos next_progress = t0 + kNanosPerSecond;
  while (true) {
    const Nanos t = std::min({next_capture, next_policy, next_command});
    if (limits.duration > 0 && t - t0 >= limits.duration) break;
    if (loop.input_ended() || stop_now(limits)) break;
    clock.set(t);
    // Equal deadlines in a fixed order: the observation, then the policy, then the command.
    if (t == next_capture) {
      loop.capture_tick(t);
      ++m.capture_thread.ticks;
      next_capture += s.camera_period;
    }
    if (t == next_policy) {
      loop.policy_tick(t);
      ++m.policy_thread.ticks;
      next_policy += s.policy_period;
    }
    if (t == next_command) {
      loop.command_tick(t);
      ++m.command_thread.ticks;
      next_command += s.command_period;
    }
    if (limits.progress && t >= next_progress) {
      limits.progress(t - t0);
      next_progress += kNanosPerSecond;
    }
  }
}

void run_realtime(ControlLoop& loop, Clock& clock, const RunLimits& limits) {
  const LoopSettings& s = loop.settings();
  if (s.lock_memory) lock_process_memory();
  LoopMetrics& m = loop.metrics();
  // Connect first, then give every thread the same origin a little ahead.
  const Nanos connect_from = clock.now();
  loop.start(connect_from + 50'000'000);
  const Nanos t0 = loop.capture_start();
  const int priority = s.realtime_priority;
  PeriodicThread capture(clock, s.camera_period, m.capture_thread, [&](Nanos d) { loop.capture_tick(d); }, priority);
  PeriodicThread policy(clock, s.policy_period, m.policy_thread, [&](Nanos d) { loop.policy_tick(d); }, priority);
  PeriodicThread command(clock, s.command_period, m.command_thread, [&](Nanos d) { loop.command_tick(d); }, priority);
  capture.start(loop.capture_start());
  policy.start(loop.policy_start());
  command.start(loop.command_start());

  Nanos next_check = std::max(clock.now(), t0);
  Nanos next_progress = t0 + kNanosPerSecond;
  while (true) {
    next_check += 20'000'000;  // the supervisor wakes at 50 Hz; the loop threads do the work
    clock.sleep_until(next_check);
    const Nanos now = clock.now();
    if (limits.duration > 0 && now - t0 >= limits.duration) break;
    if (loop.input_ended() || stop_now(limits)) break;
    if (capture.failed() || policy.failed() || command.failed()) break;
    if (limits.progress && now >= next_progress) {
      limits.progress(now - t0);
      next_progress += kNanosPerSecond;
    }
  }
  // The command thread stops last: it keeps streaming the held command until the others are done.
  capture.stop();
  policy.stop();
  command.stop();
  for (const PeriodicThread* t : {&capture, &policy, &command}) {
    if (t->failed()) std::rethrow_exception(t->error());
  }
}

}  // namespace omni::robot
