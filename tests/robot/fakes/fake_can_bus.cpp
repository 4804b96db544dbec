#include "fakes/fake_can_bus.h"

#include <linux/can/error.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <stdexcept>

#include "drivers/linkerhand_l10.h"

namespace omni::robot::fakes {

FakeCanBus::FakeCanBus(canid_t hand_id) : id_(hand_id) {
  positions_.fill(255);  // open
  if (::pipe(wake_) != 0) throw std::runtime_error("fake can: pipe");
  thread_ = std::thread([this] { serve(); });
}

FakeCanBus::~FakeCanBus() {
  stop_ = true;
  const char byte = 0;
  [[maybe_unused]] const ssize_t n = ::write(wake_[1], &byte, 1);
  thread_.join();
  std::lock_guard lock(mutex_);
  if (bus_ >= 0) ::close(bus_);
  ::close(wake_[0]);
  ::close(wake_[1]);
}

link::FileDescriptor FakeCanBus::open_endpoint() {
  if (down_) throw LinkError("fake can: CAN interface fake0: No such device");
  int ends[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, ends) != 0) throw std::runtime_error("fake can: socketpair");
  {
    std::lock_guard lock(mutex_);
    if (bus_ >= 0) ::close(bus_);
    bus_ = ends[1];
  }
  const char byte = 0;
  [[maybe_unused]] const ssize_t n = ::write(wake_[1], &byte, 1);  // poll the new end
  return link::FileDescriptor(ends[0]);
}

void FakeCanBus::set_faults(const std::array<std::uint8_t, 5>& first, const std::array<std::uint8_t, 5>& second) {
  std::lock_guard lock(mutex_);
  faults1_ = first;
  faults2_ = second;
}

void FakeCanBus::send_error_frame(canid_t error_class) {
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | error_class;
  frame.can_dlc = CAN_ERR_DLC;
  std::lock_guard lock(mutex_);
  if (bus_ < 0) return;
  [[maybe_unused]] const ssize_t n = ::send(bus_, &frame, sizeof frame, MSG_NOSIGNAL);
}

void FakeCanBus::drop_link() {
  std::lock_guard lock(mutex_);
  if (bus_ >= 0) ::close(bus_);
  bus_ = -1;
}

std::array<std::uint8_t, 10> FakeCanBus::positions() const {
  std::lock_guard lock(mutex_);
  return positions_;
}

void FakeCanBus::set_positions(const std::array<std::uint8_t, 10>& raw) {
  std::lock_guard lock(mutex_);
  positions_ = raw;
}

// Called with mutex_ held.
void FakeCanBus::reply(std::uint8_t function, const std::uint8_t* data, std::size_t size) {
  if (silent_ || bus_ < 0) return;
  const can_frame frame = linkerhand::encode(id_, function, std::span(data, size));
  [[maybe_unused]] const ssize_t n = ::send(bus_, &frame, sizeof frame, MSG_NOSIGNAL);
}

void FakeCanBus::serve() {
  while (!stop_) {
    int bus;
    {
      std::lock_guard lock(mutex_);
      bus = bus_;
    }
    pollfd entries[2] = {{wake_[0], POLLIN, 0}, {bus, POLLIN, 0}};
    ::poll(entries, bus >= 0 ? 2 : 1, 50);
    if (entries[0].revents & POLLIN) {
      char drain[16];
      [[maybe_unused]] const ssize_t n = ::read(wake_[0], drain, sizeof drain);
    }
    if (bus < 0 || !(entries[1].revents & (POLLIN | POLLHUP))) continue;
    can_frame frame{};
    std::lock_guard lock(mutex_);
    if (bus_ != bus) continue;  // replaced or dropped meanwhile
    const ssize_t n = ::recv(bus_, &frame, sizeof frame, MSG_DONTWAIT);
    if (n == 0) {  // the driver closed its end
      ::close(bus_);
      bus_ = -1;
      continue;
    }
    if (n != static_cast<ssize_t>(sizeof frame)) continue;
    if (frame.can_id != id_ || frame.can_dlc < 1 || frame.can_dlc > 8) {
      ++foreign_frames_;
      continue;
    }
    const std::uint8_t function = frame.data[0];
    const std::size_t size = frame.can_dlc - 1u;
    switch (function) {
      case linkerhand::kRequestState:
        ++state_requests_;
        reply(linkerhand::kJoints0To5, positions_.data(), 6);
        reply(linkerhand::kJoints6To9, positions_.data() + 6, 4);
        break;
      case linkerhand::kJoints0To5:
      case linkerhand::kJoints6To9: {
        const bool low = function == linkerhand::kJoints0To5;
        const std::size_t count = low ? 6 : 4;
        std::uint8_t* target = positions_.data() + (low ? 0 : 6);
        if (size == count) {
          std::copy_n(frame.data + 1, count, target);  // instant motion
          ++position_commands_;
        }
        reply(function, target, count);  // an empty frame is a plain query
        break;
      }
      case linkerhand::kFaults1:
        reply(function, faults1_.data(), faults1_.size());
        break;
      case linkerhand::kFaults2:
        reply(function, faults2_.data(), faults2_.size());
        break;
      default:
        ++foreign_frames_;
    }
  }
}

}  // namespace omni::robot::fakes
