#include "fakes/fake_inspire_hand.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>

#include "drivers/inspire_hand.h"

namespace omni::robot::fakes {

namespace {
void write_fully(int fd, const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n <= 0) return;  // the test is over or the pty is gone
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}
}  // namespace

FakeInspireHand::FakeInspireHand(std::uint8_t hand_id) : hand_id_(hand_id) {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) throw std::runtime_error("fake inspire: no pty");
  slave_path_ = ::ptsname(master_);
  // Our own slave handle keeps the pty alive while the driver closes and reopens it, and
  // sets raw mode before anyone writes (a cooked pty would translate and echo bytes).
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  termios tty{};
  ::tcgetattr(slave_, &tty);
  ::cfmakeraw(&tty);
  ::tcsetattr(slave_, TCSANOW, &tty);
  if (::pipe(wake_) != 0) throw std::runtime_error("fake inspire: pipe");
  // A hand at rest: fully open, default speed and force.
  set_registers(inspire::kAngleSet, {1000, 1000, 1000, 1000, 1000, 1000});
  set_registers(inspire::kAngleAct, {1000, 1000, 1000, 1000, 1000, 1000});
  set_registers(inspire::kSpeedSet, {1000, 1000, 1000, 1000, 1000, 1000});
  set_registers(inspire::kForceSet, {1000, 1000, 1000, 1000, 1000, 1000});
  thread_ = std::thread([this] { serve(); });
}

FakeInspireHand::~FakeInspireHand() {
  stop_ = true;
  const char byte = 0;
  [[maybe_unused]] const ssize_t n = ::write(wake_[1], &byte, 1);
  thread_.join();
  ::close(slave_);
  ::close(master_);
  ::close(wake_[0]);
  ::close(wake_[1]);
}

std::array<std::uint16_t, 6> FakeInspireHand::registers(std::uint16_t address) const {
  std::lock_guard lock(mutex_);
  std::array<std::uint16_t, 6> values;
  for (int i = 0; i < 6; ++i) values[i] = static_cast<std::uint16_t>(memory_[address + 2 * i] | (memory_[address + 2 * i + 1] << 8));
  return values;
}

void FakeInspireHand::set_registers(std::uint16_t address, const std::array<std::uint16_t, 6>& values) {
  std::lock_guard lock(mutex_);
  for (int i = 0; i < 6; ++i) {
    memory_[address + 2 * i] = static_cast<std::uint8_t>(values[i] & 0xFF);
    memory_[address + 2 * i + 1] = static_cast<std::uint8_t>(values[i] >> 8);
  }
}

void FakeInspireHand::set_byte(std::uint16_t address, std::uint8_t value) {
  std::lock_guard lock(mutex_);
  memory_[address] = value;
}

void FakeInspireHand::send(std::uint8_t command, std::uint16_t address, const std::uint8_t* data, std::size_t size) {
  if (silent_) return;
  std::array<std::uint8_t, inspire::kMaxFrame> frame;
  const std::size_t n = inspire::encode(inspire::kReplyHeader0, inspire::kReplyHeader1, hand_id_, command, address,
                                        std::span(data, size), frame);
  if (corrupt_ > 0) {
    --corrupt_;
    frame[7 + size / 2] ^= 0x5A;  // a data (or checksum) byte: the checksum no longer matches
  }
  if (noise_) {
    const std::uint8_t junk[] = {0x00, 0xFF, 0x13, 0xEB, 0x37, 0x90};
    write_fully(master_, junk, sizeof junk);
  }
  if (split_) {
    const std::size_t first = n / 2;
    write_fully(master_, frame.data(), first);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
    write_fully(master_, frame.data() + first, n - first);
  } else {
    write_fully(master_, frame.data(), n);
  }
}

void FakeInspireHand::answer(const std::uint8_t* request, std::size_t size) {
  (void)size;
  inspire::FrameDecoder decoder(inspire::kRequestHeader0, inspire::kRequestHeader1);
  decoder.push(std::span(request, size));
  inspire::Frame frame;
  while (true) {
    const auto result = decoder.next(frame);
    if (result == inspire::FrameDecoder::Result::need_more) return;
    if (result == inspire::FrameDecoder::Result::bad_checksum) {
      ++bad_requests_;
      continue;  // a device ignores a frame it cannot trust
    }
    ++requests_;
    if (frame.id != hand_id_) continue;
    if (frame.command == inspire::kRead && frame.size == 1 && frame.address + frame.data[0] <= memory_.size()) {
      std::array<std::uint8_t, inspire::kMaxData> data;
      const std::size_t count = std::min<std::size_t>(frame.data[0], data.size());
      {
        std::lock_guard lock(mutex_);
        std::copy_n(memory_.begin() + frame.address, count, data.begin());
      }
      send(inspire::kRead, frame.address, data.data(), count);
    } else if (frame.command == inspire::kWrite && frame.address + frame.size <= memory_.size()) {
      {
        std::lock_guard lock(mutex_);
        std::copy_n(frame.data.begin(), frame.size, memory_.begin() + frame.address);
        if (frame.address == inspire::kAngleSet && frame.size == 12) {
          std::copy_n(frame.data.begin(), 12, memory_.begin() + inspire::kAngleAct);  // instant motion
        }
      }
      if (frame.address == inspire::kAngleSet) ++angle_writes_;
      const std::uint8_t ok = 1;
      send(inspire::kWrite, frame.address, &ok, 1);
    } else {
      ++bad_requests_;
    }
  }
}

void FakeInspireHand::serve() {
  // Requests can arrive split too: keep undecoded bytes between reads.
  std::array<std::uint8_t, 1024> pending;
  std::size_t size = 0;
  while (!stop_) {
    pollfd entries[2] = {{wake_[0], POLLIN, 0}, {master_, POLLIN, 0}};
    ::poll(entries, 2, 50);
    if (!(entries[1].revents & POLLIN)) continue;
    const ssize_t n = ::read(master_, pending.data() + size, pending.size() - size);
    if (n <= 0) continue;
    size += static_cast<std::size_t>(n);
    // Answer every complete frame; keep an incomplete tail for the next read.
    std::size_t start = 0;
    while (size - start >= 5) {
      if (pending[start] != inspire::kRequestHeader0 || pending[start + 1] != inspire::kRequestHeader1) {
        ++start;
        continue;
      }
      const std::size_t total = 5 + pending[start + 3];
      if (size - start < total) break;
      answer(pending.data() + start, total);
      start += total;
    }
    std::copy(pending.begin() + static_cast<std::ptrdiff_t>(start), pending.begin() + static_cast<std::ptrdiff_t>(size), pending.begin());
    size -= start;
    if (size == pending.size()) size = 0;  // garbage filled the buffer
  }
}

}  // namespace omni::robot::fakes
