// Limb driver "inspire": an Inspire RH56DFX dexterous hand (6 DOF) on RS485 through a
// serial port (termios, 115200 8N1), speaking the vendor's framed register protocol:
//
//   request  EB 90 | id | len | cmd | addr lo | addr hi | data... | checksum
//   reply    90 EB | id | len | cmd | addr lo | addr hi | data... | checksum
//   len = data length + 3; checksum = low byte of the sum of every byte from id on;
//   cmd 0x11 reads (data: one byte, the number of bytes to read), 0x12 writes.
//
//   - {driver: inspire, name: right_hand, device: /dev/ttyUSB0, baud: 115200, hand_id: 1,
//      reply_timeout_s: 0.05, speed: 1000, force: 500, limits: {...}}
//
// Angles: six 16-bit little-endian registers 0..1000 in the order pinky, ring, middle,
// index, thumb bend, thumb rotation, with 1000 = open; the app's normalized hand values
// (0 open .. 1 closed) are converted here: raw = round((1 - q) * 1000). Each read is one
// request/reply of ANGLE_ACT, each command one write of ANGLE_SET answered by an ack: the
// bus is half duplex, one transaction at a time. A reply that does not arrive in time, or
// arrives with a wrong checksum, is a LinkError; bytes before a reply header (an adapter's
// echo, line noise) are skipped.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "drivers/device_limb.h"
#include "drivers/link_io.h"

namespace omni::robot {

namespace inspire {

// Frame layout, commands, registers and value ranges: Inspire "RH56 series user manual"
// (register table, section 2.4), as implemented by public SDKs that drive the hand over
// serial (e.g. NYU-robot-learning/inspire-sdk hand_sdk.py: EB 90 header, len = data + 3,
// checksum = sum from id & 0xFF, 0x11 read / 0x12 write, replies parsed from offset 7).
inline constexpr std::uint8_t kRequestHeader0 = 0xEB, kRequestHeader1 = 0x90;
inline constexpr std::uint8_t kReplyHeader0 = 0x90, kReplyHeader1 = 0xEB;
inline constexpr std::uint8_t kRead = 0x11, kWrite = 0x12;
inline constexpr std::uint16_t kAngleSet = 1486, kForceSet = 1498, kSpeedSet = 1522, kAngleAct = 1546,
                               kForceAct = 1582, kError = 1606, kStatus = 1612, kTemp = 1618;
inline constexpr std::size_t kFingers = 6;  // pinky, ring, middle, index, thumb bend, thumb rotation
// 1000 = fully open, 0 = closed: the Unitree/UBTech Inspire integrations document "1.0
// means fully open" for the same registers scaled to 0..1, and correlllab/rh56_controller's
// joint mapping is angle = limit * (1 - raw / 1000).
inline constexpr int kRawOpen = 1000;
inline constexpr std::uint8_t kDefaultHandId = 1;
inline constexpr int kDefaultBaud = 115200;
inline constexpr std::size_t kMaxData = 64;
inline constexpr std::size_t kMaxFrame = 8 + kMaxData;

std::uint8_t checksum(std::span<const std::uint8_t> id_to_last_data);
// A complete request frame into `out` (at least kMaxFrame bytes); the frame's size.
std::size_t encode(std::uint8_t header0, std::uint8_t header1, std::uint8_t id, std::uint8_t command,
                   std::uint16_t address, std::span<const std::uint8_t> data, std::span<std::uint8_t> out);
inline std::size_t encode_read(std::uint8_t id, std::uint16_t address, std::uint8_t bytes, std::span<std::uint8_t> out) {
  const std::uint8_t data[1] = {bytes};
  return encode(kRequestHeader0, kRequestHeader1, id, kRead, address, data, out);
}
inline std::size_t encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                                std::span<std::uint8_t> out) {
  return encode(kRequestHeader0, kRequestHeader1, id, kWrite, address, data, out);
}

struct Frame {
  std::uint8_t id = 0, command = 0;
  std::uint16_t address = 0;
  std::array<std::uint8_t, kMaxData> data{};
  std::size_t size = 0;
};

// Cuts frames with a given two-byte header out of a byte stream that may arrive in pieces,
// with noise before a header. Fixed buffer, bounded work per byte.
class FrameDecoder {
 public:
  enum class Result { need_more, frame, bad_checksum };
  FrameDecoder(std::uint8_t header0, std::uint8_t header1) : header0_(header0), header1_(header1) {}

  // Appends bytes (when the buffer would overflow, the oldest bytes are dropped as noise).
  void push(std::span<const std::uint8_t> bytes);
  // The next frame, a frame whose checksum failed (its header is skipped), or need_more.
  Result next(Frame& frame);
  void clear() { size_ = 0; }
  std::uint64_t skipped_bytes() const { return skipped_; }

 private:
  void drop(std::size_t n);
  std::uint8_t header0_, header1_;
  std::array<std::uint8_t, 4 * kMaxFrame> buffer_{};
  std::size_t size_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace inspire

class InspireHand final : public DeviceLimb {
 public:
  LimbKind kind() const override { return {LimbPart::kHand, false}; }
  struct Stats {
    std::uint64_t reads = 0, writes = 0, frames_rejected = 0, connects = 0;
  };
  InspireHand(const Params& params, const LimbContext& context);
  ~InspireHand() override { close(); }
  const Stats& stats() const { return stats_; }

 private:
  void open_link() override;
  void close_link() noexcept override;
  void read_link(std::span<double> q) override;
  void command_link(std::span<const double> q) override;
  void hold_link() override;

  // One request and its reply (matching id, command and address); the reply's data.
  std::span<const std::uint8_t> transaction(std::uint8_t command, std::uint16_t address, std::span<const std::uint8_t> data,
                                            std::size_t reply_size, const char* what);
  void write_registers(std::uint16_t address, std::span<const std::uint16_t, inspire::kFingers> values, const char* what);
  void read_angles();

  std::string device_;
  int baud_;
  std::uint8_t hand_id_;
  double reply_timeout_s_;
  int speed_, force_;  // -1: leave the hand's setting
  link::FileDescriptor port_;
  inspire::FrameDecoder decoder_{inspire::kReplyHeader0, inspire::kReplyHeader1};
  inspire::Frame reply_;
  std::array<std::uint8_t, inspire::kMaxFrame> request_{};
  std::array<std::uint16_t, inspire::kFingers> measured_{};
  Stats stats_;
};

}  // namespace omni::robot
