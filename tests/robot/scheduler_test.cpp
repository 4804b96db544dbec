// The schedulers run any set of stages: the simulated one in deadline order (equal deadlines
// in the listed order) until the duration or a stop; and each stage's realtime priority is
// the run's minus its offset.
#include "loop/scheduler.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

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

}  // namespace
}  // namespace omni::robot
