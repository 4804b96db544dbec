#include "loop/scheduler.h"

#include <algorithm>
#include <exception>
#include <memory>

#include "loop/periodic_thread.h"

namespace omni::robot {

namespace {

bool stop_now(const RunLimits& limits) { return limits.should_stop && limits.should_stop(); }

}  // namespace

int stage_priority(const Schedule& run, const ScheduledStage& stage) {
  return run.realtime_priority > 0 ? std::max(1, run.realtime_priority - stage.priority_below) : 0;
}

void run_simulated(const Schedule& run, SimulatedClock& clock, const RunLimits& limits) {
  const Nanos t0 = clock.now();
  const std::vector<ScheduledStage> stages = run.start(t0);
  std::vector<Nanos> next(stages.size());
  for (std::size_t i = 0; i < stages.size(); ++i) next[i] = stages[i].start;
  Nanos next_progress = t0 + kNanosPerSecond;
  while (!stages.empty()) {
    const Nanos t = *std::min_element(next.begin(), next.end());
    if (limits.duration > 0 && t - t0 >= limits.duration) break;
    if (stop_now(limits)) break;
    clock.set(t);
    for (std::size_t i = 0; i < stages.size(); ++i) {
      if (next[i] != t) continue;
      stages[i].tick(t);
      if (stages[i].stats) ++stages[i].stats->ticks;
      next[i] += stages[i].period;
    }
    if (limits.progress && t >= next_progress) {
      limits.progress(t - t0);
      next_progress += kNanosPerSecond;
    }
  }
}

void run_realtime(const Schedule& run, Clock& clock, const RunLimits& limits) {
  if (run.lock_memory) lock_process_memory();
  // Connect first, then give every thread the same origin a little ahead.
  const Nanos t0 = clock.now() + 50'000'000;
  const std::vector<ScheduledStage> stages = run.start(t0);
  std::vector<std::unique_ptr<PeriodicThread>> threads;
  for (const ScheduledStage& s : stages) {
    threads.push_back(std::make_unique<PeriodicThread>(clock, s.period, *s.stats, s.tick, stage_priority(run, s), s.cpus));
  }
  for (std::size_t i = 0; i < stages.size(); ++i) threads[i]->start(stages[i].start);

  Nanos next_check = std::max(clock.now(), t0);
  Nanos next_progress = t0 + kNanosPerSecond;
  while (true) {
    next_check += 20'000'000;  // the supervisor wakes at 50 Hz; the stage threads do the work
    clock.sleep_until(next_check);
    const Nanos now = clock.now();
    if (limits.duration > 0 && now - t0 >= limits.duration) break;
    if (stop_now(limits)) break;
    if (std::any_of(threads.begin(), threads.end(), [](const auto& t) { return t->failed(); })) break;
    if (limits.progress && now >= next_progress) {
      limits.progress(now - t0);
      next_progress += kNanosPerSecond;
    }
  }
  // In the order listed: the command stage (listed after the others) stops last and keeps
  // streaming the held command until the others are done.
  for (auto& t : threads) t->stop();
  for (const auto& t : threads) {
    if (t->failed()) std::rethrow_exception(t->error());
  }
}

}  // namespace omni::robot
