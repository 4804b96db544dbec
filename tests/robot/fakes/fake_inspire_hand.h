// A fake Inspire RH56 hand on a pseudo-terminal pair: the driver opens slave_path() as its
// serial port; a thread serves the master side with the framed register protocol
// (checksums checked on every request, requests for another hand id ignored, replies
// 90 EB ...). A write of ANGLE_SET moves ANGLE_ACT there at once.
//
// Faults: corrupt_replies(n) flips one byte in each of the next n replies (the checksum
// then fails); split_replies() writes each reply in two pieces a few ms apart; noise()
// sends junk bytes before each reply; silent() answers nothing.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace omni::robot::fakes {

class FakeInspireHand {
 public:
  explicit FakeInspireHand(std::uint8_t hand_id = 1);
  ~FakeInspireHand();
  FakeInspireHand(const FakeInspireHand&) = delete;
  FakeInspireHand& operator=(const FakeInspireHand&) = delete;

  const std::string& slave_path() const { return slave_path_; }

  void corrupt_replies(int n) { corrupt_ = n; }
  void split_replies(bool on) { split_ = on; }
  void noise(bool on) { noise_ = on; }
  void silent(bool on) { silent_ = on; }

  // Six 16-bit registers starting at `address` (ANGLE_SET, ANGLE_ACT, ...).
  std::array<std::uint16_t, 6> registers(std::uint16_t address) const;
  void set_registers(std::uint16_t address, const std::array<std::uint16_t, 6>& values);
  void set_byte(std::uint16_t address, std::uint8_t value);
  std::uint64_t requests() const { return requests_; }
  std::uint64_t bad_requests() const { return bad_requests_; }
  std::uint64_t angle_writes() const { return angle_writes_; }

 private:
  void serve();
  void answer(const std::uint8_t* request, std::size_t size);
  void send(std::uint8_t command, std::uint16_t address, const std::uint8_t* data, std::size_t size);

  std::uint8_t hand_id_;
  int master_ = -1, slave_ = -1, wake_[2] = {-1, -1};
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, split_{false}, noise_{false}, silent_{false};
  std::atomic<int> corrupt_{0};
  std::atomic<std::uint64_t> requests_{0}, bad_requests_{0}, angle_writes_{0};
  mutable std::mutex mutex_;
  std::array<std::uint8_t, 4096> memory_{};  // byte-addressed register file
};

}  // namespace omni::robot::fakes
