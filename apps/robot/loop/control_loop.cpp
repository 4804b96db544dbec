#include "loop/control_loop.h"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace omni::robot {

namespace {

double rate_key(const Params& rates, std::string_view key, double fallback) {
  const double hz = rates.number(key, fallback);
  if (!(hz >= 0.1 && hz <= 10000)) rates.fail(key, "must be a rate from 0.1 to 10000 Hz");
  return hz;
}

// loop.cpu_affinity.<stage>: CPU indices this machine has (empty: any CPU).
std::vector<int> cpu_list(const Params& affinity, std::string_view stage) {
  const long cpus = std::min<long>(sysconf(_SC_NPROCESSORS_CONF), CPU_SETSIZE);
  std::vector<int> list;
  for (double c : affinity.numbers(stage, {})) {
    if (!(c >= 0 && c < static_cast<double>(cpus) && c == std::floor(c))) {
      affinity.fail(stage, "expected CPU indices 0.." + std::to_string(cpus - 1) + " (this machine's), got " +
                               std::to_string(c));
    }
    list.push_back(static_cast<int>(c));
  }
  return list;
}

LoopDevices checked(LoopDevices devices) {
  check(devices.actor && devices.robot, "control loop: an action stage and a robot are needed");
  return devices;
}

// Clamps q into the joint ranges; true when a value moved.
bool clamp_to(const JointLimits& limits, std::span<double> q) {
  bool clamped = false;
  for (std::size_t d = 0; d < q.size(); ++d) {
    const double v = std::clamp(q[d], limits.lower[d], limits.upper[d]);
    clamped = clamped || v != q[d];
    q[d] = v;
  }
  return clamped;
}

}  // namespace

LoopSettings LoopSettings::from_config(const Params& rates, const Params& smoothing, const Params& safety,
                                       const Params& loop) {
  LoopSettings s;
  s.camera_hz = rate_key(rates, "camera_hz", 30);
  s.policy_hz = rate_key(rates, "policy_hz", 30);
  s.command_hz = rate_key(rates, "command_hz", 100);
  rates.reject_unknown();
  s.camera_period = period_from_hz(s.camera_hz);
  s.policy_period = period_from_hz(s.policy_hz);
  s.command_period = period_from_hz(s.command_hz);

  s.ensemble_k = smoothing.number("ensemble_k", 0.01);
  if (!(s.ensemble_k >= 0 && s.ensemble_k <= 100)) smoothing.fail("ensemble_k", "must be a number from 0 to 100");
  smoothing.reject_unknown();

  s.watchdog = WatchdogSettings::from_config(safety.child("watchdog"), s.camera_period, s.policy_period);
  safety.reject_unknown();

  s.simulated = loop.choice("clock", {"realtime", "simulated"}, "realtime") == "simulated";
  const std::int64_t priority = loop.integer("realtime_priority", 0);
  if (priority < 0 || priority > 99) loop.fail("realtime_priority", "must be 0 (off) or a SCHED_FIFO priority 1..99");
  s.realtime_priority = static_cast<int>(priority);
  const Params affinity = loop.child("cpu_affinity");
  s.capture_cpus = cpu_list(affinity, "capture");
  s.policy_cpus = cpu_list(affinity, "policy");
  s.command_cpus = cpu_list(affinity, "command");
  affinity.reject_unknown();
  s.lock_memory = loop.flag("lock_memory", s.realtime_priority > 0);
  const double offset = loop.number("policy_offset_s", 0.005);
  if (!(offset >= 0) || offset >= 1.0 / s.policy_hz) loop.fail("policy_offset_s", "must be >= 0 and below one policy period");
  s.policy_offset = static_cast<Nanos>(offset * 1e9 + 0.5);
  loop.reject_unknown();
  return s;
}

ControlLoop::ControlLoop(const LoopSettings& settings, LoopDevices devices, Clock& clock, const Clock& stopwatch,
                         StateMailbox& robot_state, std::size_t metrics_capacity)
    : settings_(settings),
      devices_(checked(std::move(devices))),
      clock_(clock),
      stopwatch_(stopwatch),
      robot_state_(robot_state),
      last_command_(devices_.robot->dof()),
      dof_(devices_.robot->dof()),
      chunk_size_(devices_.actor->chunk_size()),
      observations_(4, Observation{std::vector<Frame>(devices_.cameras.size()), std::vector<double>(dof_, 0.0)}),
      chunks_(8, Chunk{std::vector<float>(chunk_size_ * dof_), 0, 0}),
      ensembler_(chunk_size_, dof_, settings.ensemble_k),
      limiter_(devices_.robot->limits().max_velocity, devices_.robot->limits().max_acceleration, settings.policy_period),
      safety_(devices_.robot->limits()),
      watchdog_(settings.watchdog),
      metrics_(metrics_capacity),
      stamps_(devices_.cameras.size()),
      chunk_(chunk_size_ * dof_),
      measured_(dof_),
      target_(dof_),
      candidate_(dof_),
      command_(dof_) {
  check(robot_state_.size() == dof_, "control loop: the robot state mailbox has the wrong size");
  metrics_.capture_thread.period = settings.camera_period;
  metrics_.policy_thread.period = settings.policy_period;
  metrics_.command_thread.period = settings.command_period;
}

std::vector<ScheduledStage> ControlLoop::stages(Nanos t0) {
  start(t0);
  return {{capture_start(), settings_.camera_period, &metrics_.capture_thread, [this](Nanos d) { capture_tick(d); }, 1,
           settings_.capture_cpus},
          {policy_start(), settings_.policy_period, &metrics_.policy_thread, [this](Nanos d) { action_tick(d); }, 2,
           settings_.policy_cpus},
          {command_start(), settings_.command_period, &metrics_.command_thread, [this](Nanos d) { command_tick(d); }, 0,
           settings_.command_cpus}};
}

Schedule ControlLoop::schedule(std::vector<ScheduledStage> extra) {
  Schedule r;
  r.start = [this, extra = std::move(extra)](Nanos t0) {
    std::vector<ScheduledStage> all = stages(t0);
    for (ScheduledStage s : extra) {
      s.start += t0;
      all.insert(all.end() - 1, std::move(s));
    }
    return all;
  };
  r.realtime_priority = settings_.realtime_priority;
  r.lock_memory = settings_.lock_memory;
  return r;
}

std::int64_t ControlLoop::policy_step_at(Nanos t) const {
  const Nanos since = t - policy_start();
  return since < 0 ? -1 : since / settings_.policy_period;
}

void ControlLoop::start(Nanos t0) {
  t0_ = t0;
  devices_.robot->connect();
  devices_.robot->read(measured_);
  robot_state_.write(measured_);
  last_command_.write(measured_);
  safety_.reset(measured_);
  limiter_.reset(clock_.now(), measured_);
  started_ = true;
}

void ControlLoop::capture_tick(Nanos /*deadline*/) {
  Observation* slot = observations_.write_slot();
  if (!slot) {  // the policy stage is behind: it would skip this frame anyway
    ++observation_queue_full_;
    return;
  }
  const Nanos began = stopwatch_.now();
  const Nanos now = clock_.now();
  for (std::size_t i = 0; i < devices_.cameras.size(); ++i) {
    bool delivered = false;
    try {
      delivered = devices_.cameras[i]->grab(now, slot->frames[i]);
    } catch (const Error& e) {
      // A failed camera does not end the run: nothing is published, the policy's frames go
      // stale, the watchdog skips them and the command stage holds until the camera delivers
      // again (grab is retried every tick).
      if (camera_errors_++ == 0) first_camera_error_ = e.what();
      return;
    }
    if (!delivered) {
      input_ended_.store(true, std::memory_order_release);
      return;
    }
  }
  robot_state_.read(slot->state);
  observations_.publish();
  metrics_.capture.record(stopwatch_.now() - began);
}

void ControlLoop::action_tick(Nanos deadline) {
  ++policy_ticks_;
  Observation* observation = observations_.read_latest();
  if (!observation) {
    ++no_observation_ticks_;
    return;
  }
  const Nanos now = clock_.now();
  for (std::size_t i = 0; i < stamps_.size(); ++i) stamps_[i] = observation->frames[i].stamp;
  if (!watchdog_.cameras_fresh(now, stamps_)) {
    observations_.release();
    return;
  }
  const Nanos camera_stamp = *std::min_element(stamps_.begin(), stamps_.end());

  ActTiming timing;
  devices_.actor->act(*observation, chunk_, timing);
  metrics_.mask.record(timing.mask);
  metrics_.inference.record(timing.inference);

  if (devices_.annotation) offer_annotation(*observation, now);
  observations_.release();

  // The slow-stage check is on the loop clock (mask + inference): simulated time does not
  // move while the stage computes, so a simulated run never depends on the host's speed.
  if (!watchdog_.inference_in_time(clock_.now() - now)) return;
  if (!SafetyFilter::all_finite(chunk_)) {
    ++nonfinite_chunks_;  // never enters the ensemble: the command stage holds when none arrive
    return;
  }
  Chunk* chunk = chunks_.write_slot();
  if (!chunk) {
    ++chunk_queue_full_;
    return;
  }
  std::copy(chunk_.begin(), chunk_.end(), chunk->actions.begin());
  chunk->step = policy_step_at(deadline);
  chunk->camera_stamp = camera_stamp;
  chunks_.publish();
}

void ControlLoop::offer_annotation(const Observation& observation, Nanos now) {
  devices_.annotation->offer([&](AnnotatedTick& tick) {
    const std::size_t views = observation.frames.size();
    tick.views.resize(views);
    tick.masks.resize(views);
    for (std::size_t i = 0; i < views; ++i) {
      observation.frames[i].bgr.copyTo(tick.views[i]);  // reuses the slot's buffer once sized
      const cv::Mat* mask = devices_.actor->mask(i);
      if (mask) {
        mask->copyTo(tick.masks[i]);
      } else {
        tick.masks[i].release();
      }
    }
    const std::span<const float> attention = devices_.actor->attention();
    tick.attention.assign(attention.begin(), attention.end());
    tick.attention_height = devices_.actor->attention_height();
    tick.attention_width = devices_.actor->attention_width();
    tick.chunk.assign(chunk_.begin(), chunk_.end());
    tick.command.resize(dof_);
    last_command_.read(tick.command);
    tick.stamp = now - t0_;  // time since the start of the run
    tick.tick = policy_ticks_;
  });
}

bool ControlLoop::read_robot(Nanos now) {
  if (watchdog_.link_down()) {
    if (!watchdog_.should_reconnect(now)) return false;
    try {
      devices_.robot->connect();
      devices_.robot->read(measured_);
    } catch (const LinkError&) {
      return false;
    }
    watchdog_.link_restored();
    robot_state_.write(measured_);
    return true;
  }
  try {
    devices_.robot->read(measured_);
  } catch (const LinkError&) {
    watchdog_.link_lost(now);
    devices_.robot->hold();
    return false;
  }
  robot_state_.write(measured_);
  return true;
}

void ControlLoop::command_tick(Nanos /*deadline*/) {
  command_step(clock_.now());
  const Watchdog::Counters& w = watchdog_.counters();
  std::uint64_t holds = 0;
  for (std::uint64_t entries : w.hold_entries) holds += entries;
  holds_published_.store(holds, std::memory_order_relaxed);
  link_losses_published_.store(w.link_losses, std::memory_order_relaxed);
  reconnects_published_.store(w.reconnects, std::memory_order_relaxed);
}

ControlLoop::Progress ControlLoop::progress() const {
  return {commands_sent(), holds_published_.load(std::memory_order_relaxed),
          link_losses_published_.load(std::memory_order_relaxed), reconnects_published_.load(std::memory_order_relaxed)};
}

void ControlLoop::command_step(Nanos now) {
  read_robot(now);

  const Nanos t_smooth = stopwatch_.now();
  bool new_chunk = false;
  while (Chunk* chunk = chunks_.read_slot()) {
    if (ensembler_.add(chunk->step, chunk->actions)) {
      watchdog_.action_accepted(now);
      pending_camera_stamp_ = chunk->camera_stamp;
      new_chunk = true;
      ++chunks_accepted_;
    }
    chunks_.release();
  }

  const HoldReason reason = watchdog_.hold_reason(now);
  if (reason != HoldReason::kNone) {
    if (!holding_ && reason != HoldReason::kLinkLost) devices_.robot->hold();  // link loss held already
    holding_ = true;
    return;
  }
  bool retarget = new_chunk;
  if (holding_) {
    // Leaving a hold: start again from where the robot is now.
    safety_.reset(measured_);
    limiter_.reset(now, measured_);
    holding_ = false;
    retarget = true;
  }
  const std::int64_t step = policy_step_at(now);
  if (step != last_step_) retarget = true;
  last_step_ = step;
  // A target just past a joint's range (a closed hand's 1.0 predicted as 1.002) is the limit
  // itself, and so is a limited trajectory that carries past it: both clamped here and
  // counted; the safety filter still checks what is sent.
  if (retarget && ensembler_.action_at(step, target_)) {
    targets_clamped_ += clamp_to(devices_.robot->limits(), target_) ? 1 : 0;
    limiter_.set_target(now, target_);
  }
  limiter_.command_at(now, candidate_);
  clamp_to(devices_.robot->limits(), candidate_);
  const SafetyVerdict verdict = safety_.filter(candidate_, command_);
  if (verdict != SafetyVerdict::kSafe) {
    watchdog_.safety_hold();
    limiter_.reset(now, command_);  // restart the trajectory from the held command
  }
  const Nanos t_send = stopwatch_.now();
  metrics_.smoothing.record(t_send - t_smooth);
  try {
    devices_.robot->command(command_);
  } catch (const LinkError&) {
    watchdog_.link_lost(now);
    devices_.robot->hold();
    holding_ = true;
    return;
  }
  metrics_.send.record(stopwatch_.now() - t_send);
  commands_sent_.fetch_add(1, std::memory_order_relaxed);
  last_command_.write(command_);
  if (devices_.actions) devices_.actions->append(to_seconds(now - t0_), command_);
  if (pending_camera_stamp_ >= 0) {
    metrics_.camera_to_command.record(clock_.now() - pending_camera_stamp_);
    pending_camera_stamp_ = -1;
  }
}

void ControlLoop::finish() noexcept {
  if (started_) devices_.robot->hold();
  if (devices_.actions) {
    try {
      devices_.actions->close();
    } catch (const Error&) {
      // reported by the caller's own close()
    }
  }
  devices_.robot->close();
  started_ = false;
}

MetricCounters ControlLoop::counters() const {
  const Watchdog::Counters& w = watchdog_.counters();
  const SafetyFilter::Counters& s = safety_.counters();
  const auto d = [](std::uint64_t v) { return static_cast<double>(v); };
  MetricCounters c = {
      {"policy_ticks", d(policy_ticks_)},
      {"policy_ticks_without_observation", d(no_observation_ticks_)},
      {"chunks_accepted", d(chunks_accepted_)},
      {"targets_clamped_to_limits", d(targets_clamped_)},
      {"commands_sent", d(commands_sent())},
      {"stale_camera_ticks", d(w.stale_camera_ticks)},
      {"slow_policy_chunks_dropped", d(w.slow_policy_ticks)},
      {"nonfinite_chunks_dropped", d(nonfinite_chunks_)},
      {"observation_queue_full", d(observation_queue_full_)},
      {"camera_errors", d(camera_errors_)},
      {"chunk_queue_full", d(chunk_queue_full_)},
      {"link_losses", d(w.link_losses)},
      {"reconnects", d(w.reconnects)},
      {"safety_checked", d(s.checked)},
      {"safety_nonfinite", d(s.by_verdict[1])},
      {"safety_out_of_limits", d(s.by_verdict[2])},
      {"safety_step_too_large", d(s.by_verdict[3])},
  };
  for (std::size_t r = 1; r < kHoldReasons; ++r) {
    std::string name = to_string(static_cast<HoldReason>(r));
    std::replace(name.begin(), name.end(), ' ', '_');
    c.emplace_back("hold_ticks_" + name, d(w.hold_ticks[r]));
    c.emplace_back("holds_" + name, d(w.hold_entries[r]));
  }
  return c;
}

}  // namespace omni::robot
