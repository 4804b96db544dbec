// Limb driver "realman": a Realman RM65/RM75 arm through its controller's JSON protocol
// over TCP (every message one JSON object terminated by "\r\n").
//
//   - {driver: realman, name: right_arm, host: 192.168.1.18, port: 8080, dof: 7,
//      period_s: 0.01, max_step_deg: 10, max_speed_deg_s: 180, follow: true,
//      reply_timeout_s: 0.1, connect_timeout_s: 1.0,
//      realtime_push: {enabled: false, port: 8089, cycle_ms: 5, ip: ""},
//      reconnect_initial_s: 0.1, reconnect_max_s: 2.0, limits: {...}}
//
// period_s defaults to the app's command period (LimbContext::command_period, 1 / rates.command_hz).
//
// State: {"command":"get_current_arm_state"} -> {"state":"current_arm_state","arm_state":
// {"joint":[...],"pose":[...],"arm_err":0,"sys_err":0}}, or, with realtime_push, the UDP
// datagrams the controller pushes every cycle_ms ({"joint_status":{"joint_position":[...]}}).
// Commands: {"command":"movej_canfd","joint":[...],"follow":true,"expand":0} streamed once
// per command() without waiting for a reply (the controller answers movej_canfd only on
// some firmware, and then only to report; such lines are read and checked on the next
// state exchange). Joints on the wire are integers in 0.001 degree; the app's radians are
// converted here and nowhere else.
//
// The controller's streaming limits are enforced here before a frame leaves: per joint at
// most max_step_deg between frames and max_speed_deg_s * (time since the last frame, at most
// period_s); a frame beyond them is clamped (counted in stats(), warned on stderr), a frame
// with a non-finite value is not sent at all (the arm keeps its last target). After a gap of
// more than 5 periods (or a hold) the next frame is limited against the measured position.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "drivers/device_limb.h"
#include "drivers/link_io.h"

namespace omni::robot {

namespace realman {

// Defaults of the RM controller's Ethernet port (Realman API documentation: the Python/C
// examples connect to 192.168.1.18:8080; develop.realman-robotics.com, "movePlan").
inline constexpr const char* kDefaultHost = "192.168.1.18";
inline constexpr int kDefaultPort = 8080;
// UDP real-time push default port: from the issue (the Realman JSON docs' examples use
// 8089 and 8099); cycle is a multiple of 5 ms (JSON protocol, set_realtime_push "cycle").
inline constexpr int kDefaultPushPort = 8089;
// Streaming limits: from the issue (10 deg per joint between movej_canfd frames, 180 deg/s;
// 180 deg/s is the RM75's slowest joint's rated speed). Not in the public JSON docs we
// found: unverified there.
inline constexpr double kMaxStepDeg = 10.0;
inline constexpr double kMaxSpeedDegPerS = 180.0;
// Up to 7 arm joints (RM75) plus one expansion joint.
inline constexpr std::size_t kMaxJoints = 8;
// Joint angles on the wire: integers in 0.001 degree ("精度 0.001°", JSON protocol movej).
inline constexpr double kWirePerRadian = 180000.0 / 3.14159265358979323846;

std::int64_t to_wire(double radians);
double from_wire(std::int64_t millidegrees);

// {"command":"movej_canfd","joint":[...],"follow":true,"expand":0}\r\n written into
// `buffer` (no allocation); the view of the written text.
std::string_view format_movej_canfd(std::span<const std::int64_t> joints, bool follow, std::span<char> buffer);

enum class ReplyKind {
  arm_state,     // {"state":"current_arm_state","arm_state":{...}}
  pushed_state,  // a UDP push: {"joint_status":{"joint_position":[...]}, ...}
  command,       // {"command":"<name>", ...} an answer to a command
  other,         // valid JSON we do not use (e.g. "current_trajectory_state")
};

struct Reply {
  ReplyKind kind = ReplyKind::other;
  std::string_view name;  // the "command" or "state" value (views into the line)
  std::array<std::int64_t, kMaxJoints> joint{};
  std::size_t joints = 0;
  std::int64_t arm_err = 0, sys_err = 0;
  std::optional<bool> ok;  // "receive_state" / "state" / "set_state" when boolean
};

// Parses one message. Throws LinkError("<who>: ...") when it is not one valid JSON object,
// or when a state message has no integer joint array (or more than kMaxJoints).
Reply parse_reply(std::string_view message, std::string_view who);

// Splits a TCP byte stream into "\r\n" (or "\n") terminated lines, in a fixed buffer.
class LineBuffer {
 public:
  static constexpr std::size_t kCapacity = 16384;
  // Room to append into (compacts first); after writing n bytes call commit(n).
  std::span<std::uint8_t> space();
  void commit(std::size_t n) { end_ += n; }
  // The next complete line without its terminator (valid until the next space()).
  std::optional<std::string_view> next_line();
  // The buffer is full and holds no complete line: the peer is not speaking our protocol.
  bool jammed() const { return begin_ == 0 && end_ == kCapacity; }
  void clear() { begin_ = end_ = 0; }

 private:
  std::array<std::uint8_t, kCapacity> data_{};
  std::size_t begin_ = 0, end_ = 0;
};

}  // namespace realman

class RealmanArm final : public DeviceLimb {
 public:
  LimbKind kind() const override { return {LimbPart::kArm, false}; }
  struct Stats {
    std::uint64_t frames_sent = 0;
    std::uint64_t frames_clamped = 0;   // sent, after clamping at least one joint
    std::uint64_t frames_rejected = 0;  // not sent (non-finite values)
    std::uint64_t stream_restarts = 0;  // first frame after a gap or a hold
    std::uint64_t state_requests = 0;
    std::uint64_t pushed_states = 0;    // reads served from the UDP push
    std::uint64_t foreign_datagrams = 0;  // UDP datagrams from another address than the controller's (ignored)
    std::uint64_t connects = 0;
  };

  RealmanArm(const Params& params, const LimbContext& context);
  ~RealmanArm() override { close(); }
  const Stats& stats() const { return stats_; }
  // The UDP port this driver receives pushes on (0 before connect or without push).
  int push_port() const { return udp_.valid() ? link::local_port(udp_.get()) : 0; }

 private:
  void open_link() override;
  void close_link() noexcept override;
  void read_link(std::span<double> q) override;
  void command_link(std::span<const double> q) override;
  void hold_link() override { streaming_ = false; }  // follow mode keeps the last target

  void send(std::string_view message);
  // Reads lines until `want` answers (arm state, or a reply to command `want_command`).
  realman::Reply exchange(std::string_view request, realman::ReplyKind want, std::string_view want_command);
  void check_reply(const realman::Reply& reply) const;  // controller-reported errors
  void drain_pending_lines();
  bool take_pushed_state();
  void store_measured(const realman::Reply& reply);

  std::string host_;
  int port_;
  std::size_t joints_;
  double period_s_, reply_timeout_s_, connect_timeout_s_;
  double max_step_wire_, max_speed_wire_per_s_;
  bool follow_;
  bool push_enabled_;
  int push_port_, push_cycle_ms_;
  std::string push_ip_;

  link::FileDescriptor tcp_, udp_;
  std::uint32_t controller_address_ = 0;  // pushes are taken from this IPv4 address only
  realman::LineBuffer lines_;
  std::array<std::int64_t, realman::kMaxJoints> measured_{}, last_sent_{}, frame_{};
  std::array<char, 512> text_{};
  bool streaming_ = false;
  Nanos last_frame_time_ = 0;
  Stats stats_;
};

}  // namespace omni::robot
