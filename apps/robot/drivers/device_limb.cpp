#include "drivers/device_limb.h"

#include <cstdio>
#include <exception>

namespace omni::robot {

DeviceLimb::DeviceLimb(const Params& params, std::size_t dof, std::string device, const LimbContext& context)
    : name_(params.string("name")),
      dof_(dof),
      label_(name_ + " (" + device + ")"),
      clock_(context.clock ? context.clock : &own_clock_),
      backoff_(static_cast<Nanos>(params.number("reconnect_initial_s", 0.1) * 1e9),
               static_cast<Nanos>(params.number("reconnect_max_s", 2.0) * 1e9)) {
  if (!(params.number("reconnect_initial_s", 0.1) > 0)) params.fail("reconnect_initial_s", "must be positive");
}

void DeviceLimb::fail(const std::string& problem) const { throw LinkError(label_ + ": " + problem); }

bool DeviceLimb::connected() const {
  std::lock_guard lock(mutex_);
  return connected_;
}

int DeviceLimb::connection_failures() const {
  std::lock_guard lock(mutex_);
  return backoff_.failures();
}

void DeviceLimb::connect() {
  std::lock_guard lock(mutex_);
  // A healthy link stays: Robot::connect() reconnects every limb when one of them failed.
  if (connected_) return;
  const Nanos now = clock_->now();
  if (!backoff_.may_attempt(now)) {
    fail("not reconnecting yet (backoff: next attempt in " + std::to_string(backoff_.wait_left(now) / 1'000'000) +
         " ms after " + std::to_string(backoff_.failures()) + " failed attempts; last: " + last_error_ + ")");
  }
  try {
    open_link();
    connected_ = true;
    backoff_.succeeded();
    last_error_.clear();
  } catch (const std::exception& e) {
    close_link();
    backoff_.failed(now);
    last_error_ = e.what();
    if (dynamic_cast<const LinkError*>(&e)) throw;
    fail(std::string("connect failed: ") + e.what());
  }
}

template <typename Transaction>
void DeviceLimb::guarded(const char* what, Transaction&& transaction) {
  std::lock_guard lock(mutex_);
  if (!connected_) fail(std::string("not connected (") + what + " refused; connect() first)");
  try {
    transaction();
  } catch (const std::exception& e) {
    close_link();
    connected_ = false;
    last_error_ = e.what();
    if (dynamic_cast<const LinkError*>(&e)) throw;
    fail(std::string(what) + " failed: " + e.what());
  }
}

void DeviceLimb::read(std::span<double> q) {
  if (q.size() != dof_) fail("read() given " + std::to_string(q.size()) + " values for " + std::to_string(dof_) + " DOF");
  guarded("read", [&] { read_link(q); });
}

void DeviceLimb::command(std::span<const double> q) {
  if (q.size() != dof_) fail("command() given " + std::to_string(q.size()) + " values for " + std::to_string(dof_) + " DOF");
  guarded("command", [&] { command_link(q); });
}

void DeviceLimb::hold() noexcept {
  std::lock_guard lock(mutex_);
  if (!connected_) return;
  try {
    hold_link();
  } catch (const std::exception& e) {
    // A link that cannot even hold is gone: close it, the app reconnects later.
    std::fprintf(stderr, "%s: hold failed: %s\n", label_.c_str(), e.what());
    close_link();
    connected_ = false;
    last_error_ = e.what();
  } catch (...) {
    close_link();
    connected_ = false;
  }
}

void DeviceLimb::close() noexcept {
  std::lock_guard lock(mutex_);
  close_link();
  connected_ = false;
}

}  // namespace omni::robot
