// What every real-device limb shares: the link's life cycle. connect() opens a closed
// link (a connected limb keeps its link: the app reconnects all limbs when one failed),
// paced by a ReconnectBackoff (a call during the backoff throws at once, nothing is tried);
// read()/command() on a closed link throw; any failure inside a transaction closes the
// link (the next connect() reopens it from a clean state) and reaches the app as a
// LinkError naming the limb and the device. Anything else a transaction throws (a bug, a
// parser's exception) is turned into a LinkError too: device bytes never crash the app.
//
// One mutex per limb: the app may call read() and command() from different threads.
//
// Config keys read here (every driver): name, reconnect_initial_s (0.1), reconnect_max_s (2).
#pragma once

#include <mutex>
#include <string>

#include "core/reconnect_backoff.h"
#include "robot/limb.h"

namespace omni::robot {

class DeviceLimb : public Limb {
 public:
  std::string_view name() const final { return name_; }
  std::size_t dof() const final { return dof_; }
  void connect() final;
  void read(std::span<double> q) final;
  void command(std::span<const double> q) final;
  void hold() noexcept final;
  void close() noexcept final;

  bool connected() const;
  int connection_failures() const;  // consecutive, reset by a successful connect
  // "right_arm (realman 127.0.0.1:8080)": the start of every message of this limb.
  const std::string& label() const { return label_; }

 protected:
  DeviceLimb(const Params& params, std::size_t dof, std::string device, const LimbContext& context);

  // The device's own side, each called with the mutex held. open_link throws LinkError
  // (it may leave a half-open link: close_link follows).
  virtual void open_link() = 0;
  virtual void close_link() noexcept = 0;
  virtual void read_link(std::span<double> q) = 0;
  virtual void command_link(std::span<const double> q) = 0;
  // Keep the current position; best effort (exceptions are swallowed by hold()).
  virtual void hold_link() {}

  [[noreturn]] void fail(const std::string& problem) const;
  const Clock& clock() const { return *clock_; }

 private:
  template <typename Transaction>
  void guarded(const char* what, Transaction&& transaction);

  std::string name_;
  std::size_t dof_;
  std::string label_;
  RealtimeClock own_clock_;
  const Clock* clock_;
  ReconnectBackoff backoff_;
  mutable std::mutex mutex_;
  bool connected_ = false;
  std::string last_error_;
};

}  // namespace omni::robot
