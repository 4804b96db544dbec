// Decides when the robot must hold, and keeps the record of why. Four causes:
//   stale camera   a view's frame is older than two camera periods: the policy tick is
//                  skipped (never fed to the policy) and counted
//   slow policy    one inference took longer than max_inference: its chunk is dropped
//   no fresh action no chunk accepted within action_deadline: the command stage holds
//   lost link      the robot's read/command threw LinkError: hold, reconnect later
// The stages report to it; the command stage asks hold_reason() every tick.
//
//   safety:
//     watchdog:
//       action_deadline_s: 0.2   # hold when the newest accepted chunk is older (default 6 policy periods)
//       max_inference_s: 0.1     # drop a chunk whose inference took longer (default 3 policy periods)
//       stale_camera_periods: 2  # a frame older than this many camera periods is stale
//       reconnect_every_s: 0.5   # how often to try the lost robot link again
//
// Every counter has one writer thread (stale/slow: policy thread; hold/link: command
// thread); the totals are read after the loop has stopped.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "core/clock.h"
#include "core/params.h"

namespace omni::robot {

enum class HoldReason : std::uint8_t { kNone = 0, kNoFreshAction, kLinkLost, kSafety };
inline constexpr std::size_t kHoldReasons = 4;
const char* to_string(HoldReason reason);

struct WatchdogSettings {
  Nanos action_deadline = 0;
  Nanos max_inference = 0;
  Nanos stale_after = 0;  // camera frames older than this are stale
  Nanos reconnect_every = 0;

  // From safety.watchdog (unknown keys rejected), with defaults from the loop's periods.
  static WatchdogSettings from_config(const Params& watchdog, Nanos camera_period, Nanos policy_period);
};

class Watchdog {
 public:
  explicit Watchdog(WatchdogSettings settings);
  const WatchdogSettings& settings() const { return settings_; }

  // Policy thread. True when every stamp is fresh at `now`; false counts a stale tick.
  bool cameras_fresh(Nanos now, std::span<const Nanos> stamps);
  // Policy thread, after an inference that took `inference`: false counts a slow policy
  // (the chunk must be dropped).
  bool inference_in_time(Nanos inference);
  // Policy/command thread: a chunk was accepted at `now` (the action deadline restarts).
  void action_accepted(Nanos now);
  // Command thread: the link failed / works again.
  void link_lost(Nanos now);
  void link_restored();
  bool link_down() const { return link_down_; }
  // Command thread: time to try reconnecting?
  bool should_reconnect(Nanos now);

  // Command thread, every tick: why the robot must hold now (kNone: it may move). Counts
  // every tick held per reason, and every entry into a hold (the wait for the very first
  // action is kNoFreshAction too, but counted apart: startup_hold_ticks).
  HoldReason hold_reason(Nanos now);
  // Command thread: the safety filter rejected this tick's command (counted as a hold tick).
  void safety_hold();

  struct Counters {
    std::uint64_t stale_camera_ticks = 0;
    std::uint64_t slow_policy_ticks = 0;
    std::uint64_t link_losses = 0;
    std::uint64_t reconnects = 0;
    std::uint64_t startup_hold_ticks = 0;                    // held before the first action (not a fault)
    std::array<std::uint64_t, kHoldReasons> hold_ticks{};    // per HoldReason
    std::array<std::uint64_t, kHoldReasons> hold_entries{};  // times a hold began, per reason
    Nanos worst_stale_age = 0;                               // oldest frame seen at a stale tick
    Nanos worst_inference = 0;
  };
  // Read after the loop has stopped.
  const Counters& counters() const { return counters_; }
  // One line per cause that happened ("stale camera: 3 ticks skipped (worst 91.2 ms old)").
  std::string report() const;

 private:
  WatchdogSettings settings_;
  std::atomic<Nanos> last_action_{-1};  // written by the policy thread, read by the command thread
  bool link_down_ = false;
  Nanos last_reconnect_try_ = 0;
  HoldReason current_ = HoldReason::kNone;
  Counters counters_;
};

}  // namespace omni::robot
