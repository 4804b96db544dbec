// A fake LinkerHand L10 on a fake CAN bus: each open_endpoint() makes a SOCK_SEQPACKET
// socketpair (one can_frame per record, like a raw CAN socket), hands one end to the
// driver and serves the other from a thread. The hand answers 0x09 with its 0x01 and 0x04
// position frames, a position command by moving there and echoing its positions of that
// function, and 0x35/0x36 with its fault codes.
//
// Faults: set_faults() (nonzero motor fault codes), send_error_frame() (a CAN error frame,
// e.g. bus-off), silent(), drop_link() (closes the bus end: the driver reads end of link),
// interface_down() (open_endpoint throws, as opening a missing can0 would).
#pragma once

#include <linux/can.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <thread>

#include "drivers/link_io.h"

namespace omni::robot::fakes {

class FakeCanBus {
 public:
  explicit FakeCanBus(canid_t hand_id = 0x27);
  ~FakeCanBus();
  FakeCanBus(const FakeCanBus&) = delete;
  FakeCanBus& operator=(const FakeCanBus&) = delete;

  // The driver's end of a fresh bus (the previous one, if any, is closed).
  link::FileDescriptor open_endpoint();

  void set_faults(const std::array<std::uint8_t, 5>& first, const std::array<std::uint8_t, 5>& second);
  void send_error_frame(canid_t error_class);
  void silent(bool on) { silent_ = on; }
  void drop_link();
  void interface_down(bool on) { down_ = on; }

  std::array<std::uint8_t, 10> positions() const;
  void set_positions(const std::array<std::uint8_t, 10>& raw);
  std::uint64_t position_commands() const { return position_commands_; }
  std::uint64_t state_requests() const { return state_requests_; }
  std::uint64_t foreign_frames() const { return foreign_frames_; }

 private:
  void serve();
  void reply(std::uint8_t function, const std::uint8_t* data, std::size_t size);

  canid_t id_;
  int wake_[2] = {-1, -1};
  std::thread thread_;
  std::atomic<bool> stop_{false}, silent_{false}, down_{false};
  std::atomic<std::uint64_t> position_commands_{0}, state_requests_{0}, foreign_frames_{0};
  mutable std::mutex mutex_;  // everything below
  int bus_ = -1;
  std::array<std::uint8_t, 10> positions_{};
  std::array<std::uint8_t, 5> faults1_{}, faults2_{};
};

}  // namespace omni::robot::fakes
