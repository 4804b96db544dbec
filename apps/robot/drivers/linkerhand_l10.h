// Limb driver "linkerhand": a LinkerHand L10 dexterous hand (10 active DOF) on SocketCAN
// (classic CAN, 1 Mbit/s, standard 11-bit IDs: 0x27 right hand, 0x28 left hand). Every
// frame's first data byte is its function; the hand answers a position frame with its
// current positions of the same function:
//
//   0x01 + 6 bytes   joints 0..5 positions        0x04 + 4 bytes  joints 6..9 positions
//   0x09             request all state            0x35 / 0x36     motor fault codes (5 bytes each)
//
//   - {driver: linkerhand, name: left_hand, interface: can0, side: left, reply_timeout_s: 0.05,
//      fault_check_every: 10, state_request: all, limits: {...}}   (or can_id: 0x28 instead of side)
//
// state_request: "all" sends 0x09 (request all state) per read; "positions" sends empty 0x01
// and 0x04 frames instead, as the vendor SDK reads positions on firmware newer than V35.
// Either way the read waits for both position frames.
//
// Positions are 0..255 with 255 = open; the app's normalized values (0 open .. 1 closed)
// are converted here: raw = round((1 - q) * 255). Joint order as the vendor SDK lists it
// for the L10 (thumb bend, thumb swing, index, middle, ring, pinky, index swing, ring swing,
// pinky swing, thumb rotation) - for the swing/rotation joints "closed" simply means raw 0.
//
// The bit rate is the interface's setting (`ip link set can0 type can bitrate 1000000`);
// the driver does not configure the interface. CAN error frames (bus-off, controller
// problems) and nonzero fault codes are LinkErrors.
#pragma once

#include <linux/can.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "drivers/device_limb.h"
#include "drivers/link_io.h"

namespace omni::robot {

namespace linkerhand {

// IDs, functions, value range and the 6 + 4 split: LinkerHand's linker_hand_python_sdk
// (LinkerHand/core/can/linker_hand_l10_can.py: FrameProperty JOINT_POSITION_RCO = 0x01,
// JOINT_POSITION2_RCO = 0x04, REQUEST_DATA_RETURN = 0x09, fault codes 0x35/0x36;
// set_joint_positions sends joints[6:] as 0x04 then joints[:6] as 0x01; hand IDs 0x27/0x28,
// bitrate 1000000; its examples: "范围 0-255, 255为张开, 0为握拳" = 255 open, 0 fist).
inline constexpr canid_t kRightHandId = 0x27, kLeftHandId = 0x28;
inline constexpr std::uint8_t kJoints0To5 = 0x01, kJoints6To9 = 0x04, kRequestState = 0x09, kFaults1 = 0x35,
                              kFaults2 = 0x36;
inline constexpr std::size_t kJoints = 10, kLowJoints = 6, kHighJoints = 4, kFaultBytes = 5;
inline constexpr int kRawOpen = 255;

can_frame encode(canid_t id, std::uint8_t function, std::span<const std::uint8_t> data);

// Moves whole can_frame structs; the driver's only view of the bus.
class CanTransport {
 public:
  virtual ~CanTransport() = default;
  virtual void send(const can_frame& frame) = 0;  // throws LinkError
  // The next frame before the deadline; false on timeout. Throws LinkError on a dead link.
  virtual bool receive(can_frame& frame, const link::Deadline& deadline) = 0;
};

// Over any descriptor that carries one can_frame per read/write: a PF_CAN raw socket, or a
// SOCK_SEQPACKET socketpair in tests.
class FdCanTransport final : public CanTransport {
 public:
  // Makes `fd` non-blocking (reads wait with poll against their deadline).
  FdCanTransport(link::FileDescriptor fd, std::string who);
  void send(const can_frame& frame) override;
  bool receive(can_frame& frame, const link::Deadline& deadline) override;

 private:
  link::FileDescriptor fd_;
  std::string who_;
};

// A raw CAN socket on `interface`, receiving only `id` and error frames.
std::unique_ptr<CanTransport> open_socketcan(const std::string& interface, canid_t id, const std::string& who);

using CanTransportFactory = std::function<std::unique_ptr<CanTransport>()>;

}  // namespace linkerhand

class LinkerHandL10 final : public DeviceLimb {
 public:
  LimbKind kind() const override { return {LimbPart::kHand, false}; }
  struct Stats {
    std::uint64_t reads = 0, commands = 0, frames_rejected = 0, fault_checks = 0, connects = 0;
  };
  // `transport` opens the bus at every connect; empty: SocketCAN on the config's interface.
  LinkerHandL10(const Params& params, const LimbContext& context, linkerhand::CanTransportFactory transport = {});
  ~LinkerHandL10() override { close(); }
  const Stats& stats() const { return stats_; }
  canid_t can_id() const { return id_; }

 private:
  void open_link() override;
  void close_link() noexcept override { bus_.reset(); }
  void read_link(std::span<double> q) override;
  void command_link(std::span<const double> q) override;
  void hold_link() override { send_positions(measured_); }

  void send_positions(const std::array<std::uint8_t, linkerhand::kJoints>& raw);
  // Applies one received frame; which replies it answered (bits: 1 low, 2 high, 4/8 faults).
  unsigned handle(const can_frame& frame);
  void exchange(bool check_faults);

  std::string interface_;
  canid_t id_;
  double reply_timeout_s_;
  int fault_check_every_;
  bool request_all_;
  linkerhand::CanTransportFactory factory_;
  std::unique_ptr<linkerhand::CanTransport> bus_;
  std::array<std::uint8_t, linkerhand::kJoints> measured_{};
  Stats stats_;
};

}  // namespace omni::robot
