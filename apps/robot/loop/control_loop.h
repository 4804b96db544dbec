// The closed loop's three stages over the devices of a run, independent of who calls them:
//   capture_tick   one frame per view (model view order) + the robot state at that moment
//                  -> SPSC -> action stage (a camera that throws publishes nothing: its
//                  frames go stale and the loop holds until it delivers again)
//   action_tick    newest observation: stale check, the action stage (loop/action_stage.h:
//                  the policy's mask + pack + inference, or a teleoperator), finiteness and
//                  slow-stage checks -> SPSC -> command; a copy of the tick to the
//                  annotation worker
//   command_tick   read the robot, take new chunks into the temporal ensembler, watchdog,
//                  ensembled target at the current policy step, clamped to the joint
//                  limits (counted) -> motion limiter (clamped again) ->
//                  interpolated command -> safety filter -> robot, action log
// stages() lists them for a scheduler (loop/scheduler.h): the realtime one runs each on its
// own periodic thread, the simulated one calls them in deadline order on one thread. Decisions use the loop clock
// only; the stage latencies are measured on a separate stopwatch (the real clock), which
// never feeds back into the loop, so simulated runs repeat bit for bit.
//
//   rates:
//     camera_hz: 30        # capture stage
//     policy_hz: 30        # policy stage (one chunk per policy step)
//     command_hz: 100      # command stage (interpolated between policy steps)
//   smoothing:
//     ensemble_k: 0.01     # temporal ensembling weights exp(-k i), i = 0 the oldest prediction
//   loop:
//     clock: realtime      # realtime (wall clock, three threads) | simulated (one thread, no sleeping)
//     realtime_priority: 0 # > 0: SCHED_FIFO for the loop threads (needs CAP_SYS_NICE): the command
//                          #   thread at it, capture one below, the policy (and the runtime's
//                          #   worker threads, which inherit its priority) two below
//     cpu_affinity: {}     # per stage thread, the CPUs it may run on: {command: [1], capture: [0],
//                          #   policy: [0]} (the runtime's workers inherit the policy thread's);
//                          #   absent: any CPU
//     lock_memory: false   # mlockall before the loop (default: true when realtime_priority > 0)
//                          #   (a memlock limit, ulimit -l, below the process size: a warning, no lock)
//     policy_offset_s: 0.005  # the policy stage runs this long after the capture stage
//   safety: {watchdog: {...}}  # loop/watchdog.h
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/clock.h"
#include "core/params.h"
#include "loop/action_log.h"
#include "loop/action_stage.h"
#include "loop/annotation_worker.h"
#include "loop/metrics.h"
#include "loop/motion_limiter.h"
#include "loop/safety.h"
#include "loop/scheduler.h"
#include "loop/spsc_queue.h"
#include "loop/state_mailbox.h"
#include "loop/temporal_ensembler.h"
#include "loop/watchdog.h"
#include "robot/robot.h"

namespace omni::robot {

struct LoopSettings {
  double camera_hz = 30, policy_hz = 30, command_hz = 100;
  Nanos camera_period = 0, policy_period = 0, command_period = 0;
  Nanos policy_offset = 0;
  bool simulated = false;
  int realtime_priority = 0;
  std::vector<int> capture_cpus, policy_cpus, command_cpus;  // loop.cpu_affinity (empty: any CPU)
  bool lock_memory = false;
  double ensemble_k = 0.01;
  WatchdogSettings watchdog;

  // Each section's unknown keys are rejected.
  static LoopSettings from_config(const Params& rates, const Params& smoothing, const Params& safety,
                                  const Params& loop);
};

// What the loop drives; owned by the caller, alive for the loop's lifetime.
struct LoopDevices {
  std::vector<Camera*> cameras;  // in the model's view order
  ActionStage* actor = nullptr;  // the policy stage or a teleoperator
  Robot* robot = nullptr;
  AnnotationWorker* annotation = nullptr;  // optional
  ActionLog* actions = nullptr;            // optional
};

class ControlLoop {
 public:
  // robot_state: the mailbox the cameras' read_robot_state reads (the command stage writes
  // it). metrics_capacity: samples kept per latency series.
  ControlLoop(const LoopSettings& settings, LoopDevices devices, Clock& clock, const Clock& stopwatch,
              StateMailbox& robot_state, std::size_t metrics_capacity);

  // Connects the robot, reads where it is (the first safe command) and fixes the schedule:
  // capture and command deadlines at t0 + n period, policy at t0 + offset + n period.
  void start(Nanos t0);
  Nanos capture_start() const { return t0_; }
  Nanos policy_start() const { return t0_ + settings_.policy_offset; }
  Nanos command_start() const { return t0_; }

  void capture_tick(Nanos deadline);
  void action_tick(Nanos deadline);
  void command_tick(Nanos deadline);

  // The three stages for a scheduler, from t0: start(t0) first, then capture, action,
  // command (at equal deadlines in that order).
  std::vector<ScheduledStage> stages(Nanos t0);
  // The run a scheduler drives: this loop's stages plus `extra` ones (their start is an
  // offset from t0; listed before the command stage, which stops last).
  Schedule schedule(std::vector<ScheduledStage> extra = {});

  // Hold, close the action log and the robot. Never throws.
  void finish() noexcept;

  // A camera source ended (a file without loop): the run should stop.
  bool input_ended() const { return input_ended_.load(std::memory_order_acquire); }

  const LoopSettings& settings() const { return settings_; }
  LoopMetrics& metrics() { return metrics_; }
  const LoopMetrics& metrics() const { return metrics_; }
  const Watchdog& watchdog() const { return watchdog_; }
  const SafetyFilter& safety() const { return safety_; }
  std::uint64_t commands_sent() const { return commands_sent_.load(std::memory_order_relaxed); }
  // The run so far, safe to read from another thread while the loop runs (a progress line):
  // the command thread publishes it after every tick.
  struct Progress {
    std::uint64_t commands_sent = 0, holds = 0, link_losses = 0, reconnects = 0;
  };
  Progress progress() const;
  // Failed grabs and the first one's message, after the loop stopped.
  std::uint64_t camera_errors() const { return camera_errors_; }
  const std::string& first_camera_error() const { return first_camera_error_; }
  // Every count of the run by name, for metrics.json (read after the loop stopped).
  MetricCounters counters() const;

 private:
  struct Chunk {
    std::vector<float> actions;
    std::int64_t step = 0;
    Nanos camera_stamp = 0;
  };

  std::int64_t policy_step_at(Nanos t) const;
  bool read_robot(Nanos now);
  // One command tick's work (command_tick publishes the progress after it).
  void command_step(Nanos now);
  void offer_annotation(const Observation& observation, Nanos now);

  LoopSettings settings_;
  LoopDevices devices_;
  Clock& clock_;
  const Clock& stopwatch_;
  StateMailbox& robot_state_;
  StateMailbox last_command_;
  std::size_t dof_ = 0;
  std::size_t chunk_size_ = 0;

  SpscQueue<Observation> observations_;
  SpscQueue<Chunk> chunks_;
  TemporalEnsembler ensembler_;
  MotionLimiter limiter_;
  SafetyFilter safety_;
  Watchdog watchdog_;
  LoopMetrics metrics_;

  Nanos t0_ = 0;
  std::atomic<bool> input_ended_{false};
  bool started_ = false;

  // action thread
  std::vector<Nanos> stamps_;
  std::vector<float> chunk_;  // the action stage's output, before it is queued
  std::uint64_t policy_ticks_ = 0, no_observation_ticks_ = 0, nonfinite_chunks_ = 0, chunk_queue_full_ = 0;
  // capture thread
  std::uint64_t observation_queue_full_ = 0;
  std::uint64_t camera_errors_ = 0;
  std::string first_camera_error_;
  // command thread
  std::vector<double> measured_, target_, candidate_, command_;
  std::int64_t last_step_ = -1;
  bool holding_ = false;
  Nanos pending_camera_stamp_ = -1;
  // Read by the progress line from another thread.
  std::atomic<std::uint64_t> commands_sent_{0}, holds_published_{0}, link_losses_published_{0}, reconnects_published_{0};
  std::uint64_t chunks_accepted_ = 0;
  std::uint64_t targets_clamped_ = 0;  // ensembled targets outside the joint limits
};

}  // namespace omni::robot
