#include "loop/watchdog.h"

#include <algorithm>
#include <cstdio>

namespace omni::robot {

const char* to_string(HoldReason reason) {
  switch (reason) {
    case HoldReason::kNone: return "none";
    case HoldReason::kNoFreshAction: return "no fresh action";
    case HoldReason::kLinkLost: return "robot link lost";
    case HoldReason::kSafety: return "unsafe command";
  }
  return "?";
}

namespace {

Nanos seconds_key(const Params& p, std::string_view key, Nanos fallback) {
  const double s = p.number(key, to_seconds(fallback));
  if (!(s > 0) || s > 3600) p.fail(key, "must be a positive number of seconds (at most 3600)");
  return static_cast<Nanos>(s * 1e9 + 0.5);
}

}  // namespace

WatchdogSettings WatchdogSettings::from_config(const Params& watchdog, Nanos camera_period, Nanos policy_period) {
  WatchdogSettings s;
  s.action_deadline = seconds_key(watchdog, "action_deadline_s", 6 * policy_period);
  s.max_inference = seconds_key(watchdog, "max_inference_s", 3 * policy_period);
  const double periods = watchdog.number("stale_camera_periods", 2.0);
  if (!(periods >= 1) || periods > 1000) watchdog.fail("stale_camera_periods", "must be a number from 1 to 1000");
  s.stale_after = static_cast<Nanos>(periods * static_cast<double>(camera_period));
  s.reconnect_every = seconds_key(watchdog, "reconnect_every_s", kNanosPerSecond / 2);
  watchdog.reject_unknown();
  return s;
}

Watchdog::Watchdog(WatchdogSettings settings) : settings_(settings) {}

bool Watchdog::cameras_fresh(Nanos now, std::span<const Nanos> stamps) {
  Nanos oldest_age = 0;
  for (Nanos stamp : stamps) oldest_age = std::max(oldest_age, now - stamp);
  if (oldest_age <= settings_.stale_after) return true;
  ++counters_.stale_camera_ticks;
  counters_.worst_stale_age = std::max(counters_.worst_stale_age, oldest_age);
  return false;
}

bool Watchdog::inference_in_time(Nanos inference) {
  counters_.worst_inference = std::max(counters_.worst_inference, inference);
  if (inference <= settings_.max_inference) return true;
  ++counters_.slow_policy_ticks;
  return false;
}

void Watchdog::action_accepted(Nanos now) { last_action_.store(now, std::memory_order_release); }

void Watchdog::link_lost(Nanos now) {
  if (!link_down_) ++counters_.link_losses;
  link_down_ = true;
  last_reconnect_try_ = now;
}

void Watchdog::link_restored() {
  if (link_down_) ++counters_.reconnects;
  link_down_ = false;
}

bool Watchdog::should_reconnect(Nanos now) {
  if (!link_down_ || now - last_reconnect_try_ < settings_.reconnect_every) return false;
  last_reconnect_try_ = now;
  return true;
}

HoldReason Watchdog::hold_reason(Nanos now) {
  HoldReason reason = HoldReason::kNone;
  const Nanos last = last_action_.load(std::memory_order_acquire);
  if (link_down_) {
    reason = HoldReason::kLinkLost;
  } else if (last < 0) {
    // Waiting for the first action since the start: expected, counted on its own.
    ++counters_.startup_hold_ticks;
    current_ = HoldReason::kNone;
    return HoldReason::kNoFreshAction;
  } else if (now - last > settings_.action_deadline) {
    reason = HoldReason::kNoFreshAction;
  }
  if (reason != HoldReason::kNone) {
    ++counters_.hold_ticks[static_cast<std::size_t>(reason)];
    if (current_ != reason) ++counters_.hold_entries[static_cast<std::size_t>(reason)];
  }
  current_ = reason;
  return reason;
}

void Watchdog::safety_hold() {
  constexpr auto kSafety = static_cast<std::size_t>(HoldReason::kSafety);
  ++counters_.hold_ticks[kSafety];
  if (current_ != HoldReason::kSafety) ++counters_.hold_entries[kSafety];
  current_ = HoldReason::kSafety;
}

std::string Watchdog::report() const {
  std::string text;
  char line[200];
  const auto add = [&](const char* fmt, auto... args) {
    std::snprintf(line, sizeof line, fmt, args...);
    text += line;
  };
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  add("stale camera: %llu ticks skipped", u(counters_.stale_camera_ticks));
  if (counters_.stale_camera_ticks) add(" (worst frame %.1f ms old)", to_seconds(counters_.worst_stale_age) * 1e3);
  add("\nslow policy: %llu chunks dropped (worst inference %.1f ms, limit %.1f ms)\n", u(counters_.slow_policy_ticks),
      to_seconds(counters_.worst_inference) * 1e3, to_seconds(settings_.max_inference) * 1e3);
  add("waiting for the first action: %llu command ticks\n", u(counters_.startup_hold_ticks));
  add("robot link: %llu losses, %llu reconnects\n", u(counters_.link_losses), u(counters_.reconnects));
  for (std::size_t r = 1; r < kHoldReasons; ++r) {
    add("hold (%s): %llu times, %llu command ticks\n", to_string(static_cast<HoldReason>(r)),
        u(counters_.hold_entries[r]), u(counters_.hold_ticks[r]));
  }
  return text;
}

}  // namespace omni::robot
