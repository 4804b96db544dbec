#include "drivers/realman_arm.h"

#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "drivers/json_scan.h"

namespace omni::robot {

namespace realman {

std::int64_t to_wire(double radians) { return static_cast<std::int64_t>(std::llround(radians * kWirePerRadian)); }
double from_wire(std::int64_t millidegrees) { return static_cast<double>(millidegrees) / kWirePerRadian; }

std::string_view format_movej_canfd(std::span<const std::int64_t> joints, bool follow, std::span<char> buffer) {
  std::size_t used = 0;
  auto append = [&](const char* format, auto... values) {
    const int n = std::snprintf(buffer.data() + used, buffer.size() - used, format, values...);
    if (n < 0 || static_cast<std::size_t>(n) >= buffer.size() - used) throw Error("realman: movej_canfd frame does not fit its buffer");
    used += static_cast<std::size_t>(n);
  };
  append("%s", "{\"command\":\"movej_canfd\",\"joint\":[");
  for (std::size_t i = 0; i < joints.size(); ++i) append(i == 0 ? "%lld" : ",%lld", static_cast<long long>(joints[i]));
  append("],\"follow\":%s,\"expand\":0}\r\n", follow ? "true" : "false");
  return std::string_view(buffer.data(), used);
}

namespace {

// A command reply's optional error code (absent: 0).
std::int64_t integer_member(std::string_view object, std::string_view key) {
  const auto value = json::member(object, key);
  if (!value) return 0;
  return json::integer(*value).value_or(0);
}

// A state report's error code: absent or not an integer is a broken reply, never "no error".
std::int64_t required_integer(std::string_view object, std::string_view key, std::string_view who,
                              std::string_view message) {
  const auto value = json::member(object, key);
  const auto number = value ? json::integer(*value) : std::nullopt;
  if (!number) {
    throw LinkError(std::string(who) + ": state without an integer " + std::string(key) + ": '" +
                    link::printable(message) + "'");
  }
  return *number;
}

// Joint positions in 0.001 deg: anything past a full turn either way is no arm's (and would
// overflow the driver's step arithmetic), so it is refused before any arithmetic.
constexpr std::int64_t kMaxJointWire = 360'000;

std::size_t joint_array(std::string_view array, std::span<std::int64_t> out, std::string_view who, std::string_view what) {
  const auto count = json::integers(array, out);
  if (!count) throw LinkError(std::string(who) + ": " + std::string(what) + " is not an array of at most " +
                              std::to_string(out.size()) + " integers: " + link::printable(array));
  for (std::size_t i = 0; i < *count; ++i) {
    if (out[i] < -kMaxJointWire || out[i] > kMaxJointWire) {
      throw LinkError(std::string(who) + ": " + std::string(what) + "[" + std::to_string(i) + "] = " +
                      std::to_string(out[i]) + " (0.001 deg) is outside any joint's range");
    }
  }
  return *count;
}

}  // namespace

Reply parse_reply(std::string_view message, std::string_view who) {
  const std::size_t first = message.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos || message[first] != '{' || !json::valid(message)) {
    throw LinkError(std::string(who) + ": reply does not parse as a JSON object: '" + link::printable(message) + "'");
  }
  Reply reply;
  if (const auto state = json::member(message, "state")) {
    if (const auto name = json::string(*state)) reply.name = *name;
    if (const auto flag = json::boolean(*state)) reply.ok = flag;
  }
  if (const auto command = json::member(message, "command")) {
    if (const auto name = json::string(*command)) {
      reply.kind = ReplyKind::command;
      reply.name = *name;
    }
  }
  if (const auto received = json::member(message, "receive_state")) reply.ok = json::boolean(*received);
  if (const auto set = json::member(message, "set_state")) reply.ok = json::boolean(*set);
  reply.arm_err = integer_member(message, "arm_err");
  reply.sys_err = integer_member(message, "sys_err");

  if (reply.kind != ReplyKind::command && reply.name == "current_arm_state") {
    const auto arm_state = json::member(message, "arm_state");
    const auto joint = arm_state ? json::member(*arm_state, "joint") : std::nullopt;
    if (!joint) throw LinkError(std::string(who) + ": arm state without arm_state.joint: '" + link::printable(message) + "'");
    reply.kind = ReplyKind::arm_state;
    reply.joints = joint_array(*joint, reply.joint, who, "arm_state.joint");
    reply.arm_err = required_integer(*arm_state, "arm_err", who, message);
    reply.sys_err = required_integer(*arm_state, "sys_err", who, message);
  } else if (const auto status = json::member(message, "joint_status")) {
    const auto position = json::member(*status, "joint_position");
    if (!position) throw LinkError(std::string(who) + ": pushed state without joint_status.joint_position");
    reply.kind = ReplyKind::pushed_state;
    reply.joints = joint_array(*position, reply.joint, who, "joint_status.joint_position");
    reply.arm_err = required_integer(message, "arm_err", who, message);
    reply.sys_err = required_integer(message, "sys_err", who, message);
  }
  return reply;
}

std::span<std::uint8_t> LineBuffer::space() {
  if (begin_ > 0) {
    std::memmove(data_.data(), data_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  return std::span(data_).subspan(end_);
}

std::optional<std::string_view> LineBuffer::next_line() {
  const auto* start = data_.data() + begin_;
  const auto* newline = static_cast<const std::uint8_t*>(std::memchr(start, '\n', end_ - begin_));
  if (!newline) return std::nullopt;
  std::size_t length = static_cast<std::size_t>(newline - start);
  begin_ += length + 1;
  if (length > 0 && start[length - 1] == '\r') --length;
  return std::string_view(reinterpret_cast<const char*>(start), length);
}

}  // namespace realman

namespace {

std::string device_text(const Params& params) {
  return "realman " + params.string("host", realman::kDefaultHost) + ":" +
         std::to_string(params.integer("port", realman::kDefaultPort));
}

double positive(const Params& params, std::string_view key, double fallback) {
  const double value = params.number(key, fallback);
  if (!(value > 0) || !std::isfinite(value)) params.fail(key, "must be a positive number");
  return value;
}

}  // namespace

RealmanArm::RealmanArm(const Params& params, const LimbContext& context)
    : DeviceLimb(params, static_cast<std::size_t>(std::clamp<std::int64_t>(params.integer("dof", 7), 0, 1000)),
                 device_text(params), context),
      host_(params.string("host", realman::kDefaultHost)),
      port_(static_cast<int>(params.integer("port", realman::kDefaultPort))),
      joints_(dof()),
      period_s_(positive(params, "period_s", context.command_period > 0 ? to_seconds(context.command_period) : 0.01)),
      reply_timeout_s_(positive(params, "reply_timeout_s", 0.1)),
      connect_timeout_s_(positive(params, "connect_timeout_s", 1.0)),
      max_step_wire_(positive(params, "max_step_deg", realman::kMaxStepDeg) * 1000.0),
      max_speed_wire_per_s_(positive(params, "max_speed_deg_s", realman::kMaxSpeedDegPerS) * 1000.0),
      follow_(params.flag("follow", true)) {
  if (joints_ < 1 || joints_ > realman::kMaxJoints) params.fail("dof", "must be 1.." + std::to_string(realman::kMaxJoints));
  if (port_ < 1 || port_ > 65535) params.fail("port", "must be 1..65535");
  if (max_step_wire_ > realman::kMaxStepDeg * 1000.0) params.fail("max_step_deg", "exceeds the controller's 10 deg per frame");
  if (max_speed_wire_per_s_ > realman::kMaxSpeedDegPerS * 1000.0) params.fail("max_speed_deg_s", "exceeds the controller's 180 deg/s");
  const Params push = params.child("realtime_push");
  push_enabled_ = push.flag("enabled", false);
  push_port_ = static_cast<int>(push.integer("port", realman::kDefaultPushPort));
  push_cycle_ms_ = static_cast<int>(push.integer("cycle_ms", 5));
  push_ip_ = push.string("ip", "");
  if (push_port_ < 0 || push_port_ > 65535) push.fail("port", "must be 0..65535 (0: any free port)");
  if (push_cycle_ms_ < 5 || push_cycle_ms_ % 5 != 0) push.fail("cycle_ms", "must be a positive multiple of 5");
  push.reject_unknown();
}

void RealmanArm::send(std::string_view message) { link::write_all(tcp_.get(), message, link::Deadline(reply_timeout_s_), label()); }

void RealmanArm::check_reply(const realman::Reply& reply) const {
  if (reply.arm_err != 0 || reply.sys_err != 0) {
    fail("controller reports arm_err " + std::to_string(reply.arm_err) + ", sys_err " + std::to_string(reply.sys_err) +
         (reply.name.empty() ? std::string() : " (" + std::string(reply.name) + ")"));
  }
  if (reply.kind == realman::ReplyKind::command && reply.ok == false) {
    fail("controller refused '" + std::string(reply.name) + "'");
  }
}

void RealmanArm::drain_pending_lines() {
  while (true) {
    while (const auto line = lines_.next_line()) {
      if (line->empty()) continue;
      const realman::Reply reply = realman::parse_reply(*line, label());
      check_reply(reply);
      if (reply.kind == realman::ReplyKind::arm_state) store_measured(reply);
    }
    if (lines_.jammed()) fail("reply longer than " + std::to_string(realman::LineBuffer::kCapacity) + " bytes without a line end");
    const std::size_t n = link::read_available(tcp_.get(), lines_.space(), label());
    link::quick_ack(tcp_.get());
    if (n == 0) return;
    lines_.commit(n);
  }
}

realman::Reply RealmanArm::exchange(std::string_view request, realman::ReplyKind want, std::string_view want_command) {
  drain_pending_lines();
  send(request);
  const link::Deadline deadline(reply_timeout_s_);
  // Bounded: a controller that floods other messages is as broken as a silent one.
  for (int lines_seen = 0; lines_seen < 256;) {
    while (const auto line = lines_.next_line()) {
      if (line->empty()) continue;
      ++lines_seen;
      const realman::Reply reply = realman::parse_reply(*line, label());
      if (reply.kind == want && (want != realman::ReplyKind::command || reply.name == want_command)) return reply;
      check_reply(reply);  // an unrelated message may still report an error
    }
    if (lines_.jammed()) fail("reply longer than " + std::to_string(realman::LineBuffer::kCapacity) + " bytes without a line end");
    if (!link::wait_readable(tcp_.get(), deadline, label())) {
      fail("no reply to " + std::string(want_command) + " within " + std::to_string(static_cast<int>(reply_timeout_s_ * 1000)) + " ms");
    }
    const std::size_t n = link::read_available(tcp_.get(), lines_.space(), label());
    link::quick_ack(tcp_.get());
    lines_.commit(n);
  }
  fail("no reply to " + std::string(want_command) + " among 256 other messages");
}

void RealmanArm::store_measured(const realman::Reply& reply) {
  if (reply.joints != joints_) {
    fail("state has " + std::to_string(reply.joints) + " joints, the limb is configured with " + std::to_string(joints_));
  }
  std::copy_n(reply.joint.begin(), joints_, measured_.begin());
}

void RealmanArm::open_link() {
  tcp_ = link::tcp_connect(host_, port_, connect_timeout_s_, label());
  controller_address_ = link::peer_address(tcp_.get());
  lines_.clear();
  streaming_ = false;
  ++stats_.connects;
  if (push_enabled_) {
    udp_ = link::udp_bind("", push_port_, label());
    const std::string target_ip = push_ip_.empty() ? link::local_address(tcp_.get()) : push_ip_;
    // "cycle" counts 5 ms steps (Realman JSON protocol, set_realtime_push: "为 5ms 的倍数").
    char request[256];
    std::snprintf(request, sizeof request,
                  "{\"command\":\"set_realtime_push\",\"cycle\":%d,\"enable\":true,\"port\":%d,\"ip\":\"%s\"}\r\n",
                  push_cycle_ms_ / 5, link::local_port(udp_.get()), target_ip.c_str());
    const realman::Reply reply = exchange(request, realman::ReplyKind::command, "set_realtime_push");
    if (reply.ok != true) fail("controller refused set_realtime_push");
  }
  const realman::Reply state = exchange("{\"command\":\"get_current_arm_state\"}\r\n", realman::ReplyKind::arm_state,
                                        "get_current_arm_state");
  check_reply(state);
  store_measured(state);
}

void RealmanArm::close_link() noexcept {
  tcp_.reset();
  udp_.reset();
  lines_.clear();
  streaming_ = false;
}

bool RealmanArm::take_pushed_state() {
  // Newest datagram wins; a datagram that does not parse is as bad as a TCP reply.
  std::array<std::uint8_t, 4096> datagram;
  bool fresh = false;
  for (int i = 0; i < 64; ++i) {
    sockaddr_in sender{};
    socklen_t sender_length = sizeof sender;
    const ssize_t n = ::recvfrom(udp_.get(), datagram.data(), datagram.size(), MSG_DONTWAIT,
                                 reinterpret_cast<sockaddr*>(&sender), &sender_length);
    if (n <= 0) break;
    if (sender.sin_addr.s_addr != controller_address_) {  // only the controller pushes its state
      ++stats_.foreign_datagrams;
      continue;
    }
    const std::string_view text(reinterpret_cast<const char*>(datagram.data()), static_cast<std::size_t>(n));
    const realman::Reply reply = realman::parse_reply(text, label());
    if (reply.kind != realman::ReplyKind::pushed_state) continue;
    check_reply(reply);
    store_measured(reply);
    fresh = true;
  }
  return fresh;
}

void RealmanArm::read_link(std::span<double> q) {
  if (push_enabled_ && take_pushed_state()) {
    drain_pending_lines();  // controller error reports still arrive on TCP
    ++stats_.pushed_states;
  } else {
    ++stats_.state_requests;
    const realman::Reply state = exchange("{\"command\":\"get_current_arm_state\"}\r\n", realman::ReplyKind::arm_state,
                                          "get_current_arm_state");
    check_reply(state);
    store_measured(state);
  }
  for (std::size_t i = 0; i < joints_; ++i) q[i] = realman::from_wire(measured_[i]);
}

void RealmanArm::command_link(std::span<const double> q) {
  for (double value : q) {
    if (!std::isfinite(value) || std::fabs(value) > 100.0) {
      ++stats_.frames_rejected;
      if (stats_.frames_rejected == 1 || stats_.frames_rejected % 1000 == 0) {
        std::fprintf(stderr, "%s: movej_canfd frame not sent: non-finite or absurd joint value (%llu such frames)\n",
                     label().c_str(), static_cast<unsigned long long>(stats_.frames_rejected));
      }
      return;
    }
  }
  const Nanos now = clock().now();
  const Nanos period = static_cast<Nanos>(period_s_ * 1e9);
  const bool restart = !streaming_ || now - last_frame_time_ > 5 * period;
  if (restart) ++stats_.stream_restarts;
  const double elapsed_s = restart ? period_s_ : to_seconds(std::clamp<Nanos>(now - last_frame_time_, 0, period));
  // Whole wire units, rounded down: a clamped frame never exceeds the limit.
  const auto limit = static_cast<std::int64_t>(std::floor(std::min(max_step_wire_, max_speed_wire_per_s_ * elapsed_s)));
  const auto& reference = restart ? measured_ : last_sent_;
  bool clamped = false;
  for (std::size_t i = 0; i < joints_; ++i) {
    const std::int64_t target = realman::to_wire(q[i]);
    frame_[i] = std::clamp(target, reference[i] - limit, reference[i] + limit);
    clamped = clamped || frame_[i] != target;
  }
  send(realman::format_movej_canfd(std::span(frame_).first(joints_), follow_, text_));
  std::copy_n(frame_.begin(), joints_, last_sent_.begin());
  streaming_ = true;
  last_frame_time_ = now;
  ++stats_.frames_sent;
  if (clamped) {
    ++stats_.frames_clamped;
    if (stats_.frames_clamped == 1 || stats_.frames_clamped % 1000 == 0) {
      std::fprintf(stderr, "%s: movej_canfd frame clamped to %.3f deg per joint (%llu clamped frames)\n", label().c_str(),
                   static_cast<double>(limit) / 1000.0, static_cast<unsigned long long>(stats_.frames_clamped));
    }
  }
}

namespace {
const LimbRegistry::Registration registration{
    "realman", [](const Params& params, const LimbContext& context) -> std::unique_ptr<Limb> {
      return std::make_unique<RealmanArm>(params, context);
    }};
}  // namespace

}  // namespace omni::robot
