#include "drivers/linkerhand_l10.h"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace omni::robot {

namespace linkerhand {

can_frame encode(canid_t id, std::uint8_t function, std::span<const std::uint8_t> data) {
  check(data.size() <= 7, "linkerhand: a CAN frame carries at most 7 bytes after the function");
  can_frame frame{};
  frame.can_id = id;
  frame.can_dlc = static_cast<std::uint8_t>(1 + data.size());
  frame.data[0] = function;
  std::copy(data.begin(), data.end(), frame.data + 1);
  return frame;
}

FdCanTransport::FdCanTransport(link::FileDescriptor fd, std::string who) : fd_(std::move(fd)), who_(std::move(who)) {
  const int flags = ::fcntl(fd_.get(), F_GETFL);
  if (flags < 0 || ::fcntl(fd_.get(), F_SETFL, flags | O_NONBLOCK) != 0) link::fail_errno(who_, "CAN descriptor");
}

void FdCanTransport::send(const can_frame& frame) {
  link::write_all(fd_.get(), std::span(reinterpret_cast<const std::uint8_t*>(&frame), sizeof frame), link::Deadline(0.05), who_);
}

bool FdCanTransport::receive(can_frame& frame, const link::Deadline& deadline) {
  while (true) {
    const ssize_t n = ::read(fd_.get(), &frame, sizeof frame);
    if (n == static_cast<ssize_t>(sizeof frame)) return true;
    if (n == 0) throw LinkError(who_ + ": the CAN link closed");
    if (n > 0) throw LinkError(who_ + ": short CAN frame (" + std::to_string(n) + " bytes)");
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) link::fail_errno(who_, "CAN read");
    if (!link::wait_readable(fd_.get(), deadline, who_)) return false;
  }
}

std::unique_ptr<CanTransport> open_socketcan(const std::string& interface, canid_t id, const std::string& who) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) throw LinkError(who + ": bad CAN interface name '" + interface + "'");
  link::FileDescriptor fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (!fd.valid()) link::fail_errno(who, "CAN socket");
  ifreq request{};
  std::strncpy(request.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd.get(), SIOCGIFINDEX, &request) != 0) link::fail_errno(who, "CAN interface " + interface);
  // Only our hand's frames, plus every error frame (bus-off, lost arbitration, ...).
  const can_filter filter{id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
  ::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter);
  const can_err_mask_t errors = CAN_ERR_MASK;
  ::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors);
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = request.ifr_ifindex;
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) link::fail_errno(who, "bind " + interface);
  return std::make_unique<FdCanTransport>(std::move(fd), who);
}

}  // namespace linkerhand

namespace {

canid_t hand_id(const Params& params) {
  if (params.has("can_id")) {
    const std::int64_t id = params.integer("can_id");
    if (id < 0 || id > static_cast<std::int64_t>(CAN_SFF_MASK)) params.fail("can_id", "must be a standard 11-bit CAN ID");
    params.string("side", "");  // marks it read; can_id wins
    return static_cast<canid_t>(id);
  }
  const std::string side = params.choice("side", {"right", "left"}, "right");
  return side == "left" ? linkerhand::kLeftHandId : linkerhand::kRightHandId;
}

}  // namespace

LinkerHandL10::LinkerHandL10(const Params& params, const LimbContext& context, linkerhand::CanTransportFactory transport)
    : DeviceLimb(params, linkerhand::kJoints, "linkerhand " + params.string("interface", "can0"), context),
      interface_(params.string("interface", "can0")),
      id_(hand_id(params)),
      reply_timeout_s_(params.number("reply_timeout_s", 0.05)),
      fault_check_every_(static_cast<int>(params.integer("fault_check_every", 10))),
      request_all_(params.choice("state_request", {"all", "positions"}, "all") == "all"),
      factory_(std::move(transport)) {
  if (!(reply_timeout_s_ > 0)) params.fail("reply_timeout_s", "must be positive");
  if (fault_check_every_ < 0) params.fail("fault_check_every", "must be 0 (never) or a positive count of reads");
  if (!factory_) {
    factory_ = [interface = interface_, id = id_, who = label()] { return linkerhand::open_socketcan(interface, id, who); };
  }
  measured_.fill(linkerhand::kRawOpen);
}

unsigned LinkerHandL10::handle(const can_frame& frame) {
  if (frame.can_id & CAN_ERR_FLAG) {
    char text[96];
    std::snprintf(text, sizeof text, "CAN error frame (class 0x%x%s)", frame.can_id & CAN_ERR_MASK,
                  (frame.can_id & CAN_ERR_BUSOFF) ? ", bus off" : "");
    fail(text);
  }
  if ((frame.can_id & CAN_EFF_FLAG) || (frame.can_id & CAN_SFF_MASK) != id_ || frame.can_dlc < 1 || frame.can_dlc > 8) return 0;
  const std::uint8_t function = frame.data[0];
  const std::size_t size = frame.can_dlc - 1u;
  const std::uint8_t* data = frame.data + 1;
  switch (function) {
    case linkerhand::kJoints0To5:
    case linkerhand::kJoints6To9: {
      const bool low = function == linkerhand::kJoints0To5;
      const std::size_t expected = low ? linkerhand::kLowJoints : linkerhand::kHighJoints;
      if (size != expected) {
        fail("position frame 0x" + std::string(low ? "01" : "04") + " carries " + std::to_string(size) + " bytes, expected " +
             std::to_string(expected));
      }
      std::copy_n(data, size, measured_.begin() + (low ? 0 : linkerhand::kLowJoints));
      return low ? 1u : 2u;
    }
    case linkerhand::kFaults1:
    case linkerhand::kFaults2: {
      for (std::size_t i = 0; i < size; ++i) {
        if (data[i] != 0) {
          char text[96];
          std::snprintf(text, sizeof text, "motor fault: frame 0x%02x byte %zu = 0x%02x", function, i, data[i]);
          fail(text);
        }
      }
      return function == linkerhand::kFaults1 ? 4u : 8u;
    }
    default:
      return 0;  // pressure, speed, temperature, ...: not used here
  }
}

void LinkerHandL10::exchange(bool check_faults) {
  // Earlier answers (to our position commands) are stale but may carry faults: apply them.
  can_frame frame;
  const link::Deadline now(0);
  for (int i = 0; i < 256 && bus_->receive(frame, now); ++i) handle(frame);
  if (request_all_) {
    bus_->send(linkerhand::encode(id_, linkerhand::kRequestState, {}));
  } else {
    bus_->send(linkerhand::encode(id_, linkerhand::kJoints0To5, {}));
    bus_->send(linkerhand::encode(id_, linkerhand::kJoints6To9, {}));
  }
  unsigned wanted = 1u | 2u;
  if (check_faults) {
    bus_->send(linkerhand::encode(id_, linkerhand::kFaults1, {}));
    bus_->send(linkerhand::encode(id_, linkerhand::kFaults2, {}));
    wanted |= 4u | 8u;
    ++stats_.fault_checks;
  }
  const link::Deadline deadline(reply_timeout_s_);
  unsigned seen = 0;
  for (int frames = 0; (seen & wanted) != wanted; ++frames) {
    if (frames > 1024) fail("no state among 1024 frames (bus flooded)");
    if (!bus_->receive(frame, deadline)) {
      fail("no " + std::string((seen & 3u) != 3u ? "state" : "fault code") + " reply within " +
           std::to_string(static_cast<int>(reply_timeout_s_ * 1000)) + " ms");
    }
    seen |= handle(frame);
  }
}

void LinkerHandL10::open_link() {
  bus_ = factory_();
  ++stats_.connects;
  exchange(true);
}

void LinkerHandL10::read_link(std::span<double> q) {
  ++stats_.reads;
  exchange(fault_check_every_ > 0 && stats_.reads % static_cast<std::uint64_t>(fault_check_every_) == 0);
  for (std::size_t i = 0; i < linkerhand::kJoints; ++i) q[i] = 1.0 - measured_[i] / static_cast<double>(linkerhand::kRawOpen);
}

void LinkerHandL10::send_positions(const std::array<std::uint8_t, linkerhand::kJoints>& raw) {
  // The SDK's order: joints 6..9 first, then 0..5.
  bus_->send(linkerhand::encode(id_, linkerhand::kJoints6To9, std::span(raw).subspan(linkerhand::kLowJoints)));
  bus_->send(linkerhand::encode(id_, linkerhand::kJoints0To5, std::span(raw).first(linkerhand::kLowJoints)));
}

void LinkerHandL10::command_link(std::span<const double> q) {
  std::array<std::uint8_t, linkerhand::kJoints> raw;
  for (std::size_t i = 0; i < linkerhand::kJoints; ++i) {
    if (!std::isfinite(q[i])) {
      ++stats_.frames_rejected;
      std::fprintf(stderr, "%s: positions not sent: non-finite value for DOF %zu\n", label().c_str(), i);
      return;
    }
    raw[i] = static_cast<std::uint8_t>(std::lround((1.0 - std::clamp(q[i], 0.0, 1.0)) * linkerhand::kRawOpen));
  }
  send_positions(raw);
  ++stats_.commands;
}

namespace {
const LimbRegistry::Registration registration{
    "linkerhand", [](const Params& params, const LimbContext& context) -> std::unique_ptr<Limb> {
      return std::make_unique<LinkerHandL10>(params, context);
    }};
}  // namespace

}  // namespace omni::robot
