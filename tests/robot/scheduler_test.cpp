// The schedulers run any set of stages: the simulated one in deadline order (equal deadlines
// in the listed order) until the duration or a stop; each stage's realtime priority is the
// run's minus its offset; a realtime stage's thread runs on the CPUs it was given.
#include "loop/scheduler.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/clock.h"
#include "loop/control_loop.h"

namespace omni::robot {
namespace {

TEST(Scheduler, SimulatedRunsStagesInDeadlineOrderAndListedOrderAtTies) {
  SimulatedClock clock(1000);
  std::string order;
  PeriodicStats a("a", 10, 4), b("b", 20, 4);
  Schedule run;
  run.start = [&](Nanos t0) {
    return std::vector<ScheduledStage>{{t0, 10, &a, [&, t0](Nanos d) { order += "a" + std::to_string(d - t0) + " "; }},
                                       {t0 + 5, 20, &b, [&, t0](Nanos d) { order += "b" + std::to_string(d - t0) + " "; }}};
  };
  RunLimits limits;
  limits.duration = 40;
  run_simulated(run, clock, limits);
  EXPECT_EQ(order, "a0 b5 a10 a20 b25 a30 ");
  EXPECT_EQ(a.ticks, 4u);
  EXPECT_EQ(b.ticks, 2u);
}

TEST(Scheduler, SimulatedStopsWhenAsked) {
  SimulatedClock clock;
  int ticks = 0;
  PeriodicStats s("s", 10, 4);
  Schedule run;
  run.start = [&](Nanos t0) { return std::vector<ScheduledStage>{{t0, 10, &s, [&](Nanos) { ++ticks; }}}; };
  RunLimits limits;
  limits.should_stop = [&] { return ticks == 7; };
  run_simulated(run, clock, limits);
  EXPECT_EQ(ticks, 7);
}

TEST(Scheduler, StagePrioritiesSitBelowTheRunsByTheirOffset) {
  Schedule run;
  ScheduledStage command, capture, policy;
  capture.priority_below = 1;
  policy.priority_below = 2;
  EXPECT_EQ(stage_priority(run, command), 0) << "no realtime priority asked for";
  run.realtime_priority = 10;
  EXPECT_EQ(stage_priority(run, command), 10);
  EXPECT_EQ(stage_priority(run, capture), 9);
  EXPECT_EQ(stage_priority(run, policy), 8);
  run.realtime_priority = 2;
  EXPECT_EQ(stage_priority(run, policy), 1) << "never below SCHED_FIFO's lowest";
}

TEST(Scheduler, RealtimeStageThreadsRunOnTheirCpus) {
  RealtimeClock clock;
  PeriodicStats pinned("pinned", 0, 16), free("free", 0, 16);
  std::atomic<int> pinned_count{-1}, pinned_cpu{-1}, free_count{-1};
  const auto affinity = [](std::atomic<int>& count, std::atomic<int>* only) {
    cpu_set_t set;
    CPU_ZERO(&set);
    pthread_getaffinity_np(pthread_self(), sizeof set, &set);
    count = CPU_COUNT(&set);
    if (only) *only = CPU_ISSET(0, &set) ? 0 : -1;
  };
  Schedule run;
  run.start = [&](Nanos t0) {
    return std::vector<ScheduledStage>{
        {t0, 5'000'000, &pinned, [&](Nanos) { affinity(pinned_count, &pinned_cpu); }, 0, {0}},
        {t0, 5'000'000, &free, [&](Nanos) { affinity(free_count, nullptr); }, 0, {}}};
  };
  RunLimits limits;
  limits.duration = 30'000'000;
  run_realtime(run, clock, limits);
  EXPECT_EQ(pinned_count.load(), 1);
  EXPECT_EQ(pinned_cpu.load(), 0);
  cpu_set_t process;
  CPU_ZERO(&process);
  sched_getaffinity(0, sizeof process, &process);
  EXPECT_EQ(free_count.load(), CPU_COUNT(&process)) << "a stage without cpus keeps the process's";
}

TEST(Scheduler, LoopSettingsReadCpuAffinityPerStage) {
  const auto settings = [](const std::string& loop) {
    return LoopSettings::from_config(Params(YAML::Node(), "rates"), Params(YAML::Node(), "smoothing"),
                                     Params(YAML::Node(), "safety"), Params(YAML::Load(loop), "loop"));
  };
  const LoopSettings s = settings("{cpu_affinity: {command: [0], policy: [0]}}");
  EXPECT_EQ(s.command_cpus, std::vector<int>{0});
  EXPECT_EQ(s.policy_cpus, std::vector<int>{0});
  EXPECT_TRUE(s.capture_cpus.empty());
  try {
    settings("{cpu_affinity: {command: [100000]}}");
    ADD_FAILURE() << "a CPU this machine does not have was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("loop.cpu_affinity.command"), std::string::npos) << e.what();
  }
  EXPECT_THROW(settings("{cpu_affinity: {comand: [0]}}"), ConfigError);
}

}  // namespace
}  // namespace omni::robot
