#include "drivers/inspire_hand.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace omni::robot {

namespace inspire {

std::uint8_t checksum(std::span<const std::uint8_t> id_to_last_data) {
  unsigned sum = 0;
  for (std::uint8_t byte : id_to_last_data) sum += byte;
  return static_cast<std::uint8_t>(sum & 0xFF);
}

std::size_t encode(std::uint8_t header0, std::uint8_t header1, std::uint8_t id, std::uint8_t command,
                   std::uint16_t address, std::span<const std::uint8_t> data, std::span<std::uint8_t> out) {
  check(data.size() <= kMaxData && out.size() >= 8 + data.size(), "inspire: frame too large");
  out[0] = header0;
  out[1] = header1;
  out[2] = id;
  out[3] = static_cast<std::uint8_t>(data.size() + 3);
  out[4] = command;
  out[5] = static_cast<std::uint8_t>(address & 0xFF);
  out[6] = static_cast<std::uint8_t>(address >> 8);
  std::copy(data.begin(), data.end(), out.begin() + 7);
  out[7 + data.size()] = checksum(out.subspan(2, 5 + data.size()));
  return 8 + data.size();
}

void FrameDecoder::drop(std::size_t n) {
  n = std::min(n, size_);
  std::memmove(buffer_.data(), buffer_.data() + n, size_ - n);
  size_ -= n;
}

void FrameDecoder::push(std::span<const std::uint8_t> bytes) {
  if (bytes.size() >= buffer_.size()) {
    skipped_ += size_ + bytes.size() - buffer_.size();
    bytes = bytes.last(buffer_.size());
    size_ = 0;
  } else if (size_ + bytes.size() > buffer_.size()) {
    const std::size_t excess = size_ + bytes.size() - buffer_.size();
    skipped_ += excess;
    drop(excess);
  }
  std::copy(bytes.begin(), bytes.end(), buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += bytes.size();
}

FrameDecoder::Result FrameDecoder::next(Frame& frame) {
  while (true) {
    // Skip to a header (a lone first header byte at the end may be the start of one).
    std::size_t start = 0;
    while (start < size_ && !(buffer_[start] == header0_ && (start + 1 == size_ || buffer_[start + 1] == header1_))) ++start;
    skipped_ += start;
    drop(start);
    if (size_ < 4) return Result::need_more;
    const std::size_t length = buffer_[3];
    if (length < 3 || length > kMaxData + 3) {  // not a frame of ours: resync past this header
      skipped_ += 2;
      drop(2);
      continue;
    }
    const std::size_t total = 5 + length;
    if (size_ < total) return Result::need_more;
    const std::uint8_t expected = checksum(std::span(buffer_).subspan(2, 2 + length));
    if (buffer_[4 + length] != expected) {
      skipped_ += 2;
      drop(2);
      return Result::bad_checksum;
    }
    frame.id = buffer_[2];
    frame.command = buffer_[4];
    frame.address = static_cast<std::uint16_t>(buffer_[5] | (buffer_[6] << 8));
    frame.size = length - 3;
    std::copy_n(buffer_.begin() + 7, frame.size, frame.data.begin());
    drop(total);
    return Result::frame;
  }
}

}  // namespace inspire

namespace {

speed_t baud_constant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return B0;
  }
}

int setting(const Params& params, std::string_view key) {
  const std::int64_t value = params.integer(key, -1);
  if (value != -1 && (value < 0 || value > inspire::kRawOpen)) params.fail(key, "must be 0..1000 (or absent)");
  return static_cast<int>(value);
}

}  // namespace

InspireHand::InspireHand(const Params& params, const LimbContext& context)
    : DeviceLimb(params, inspire::kFingers, "inspire " + params.string("device", "/dev/ttyUSB0"), context),
      device_(params.string("device", "/dev/ttyUSB0")),
      baud_(static_cast<int>(params.integer("baud", inspire::kDefaultBaud))),
      hand_id_(static_cast<std::uint8_t>(params.integer("hand_id", inspire::kDefaultHandId))),
      reply_timeout_s_(params.number("reply_timeout_s", 0.05)),
      speed_(setting(params, "speed")),
      force_(setting(params, "force")) {
  if (baud_constant(baud_) == B0) params.fail("baud", "unsupported rate " + std::to_string(baud_));
  const std::int64_t id = params.integer("hand_id", inspire::kDefaultHandId);
  if (id < 1 || id > 254) params.fail("hand_id", "must be 1..254");
  if (!(reply_timeout_s_ > 0)) params.fail("reply_timeout_s", "must be positive");
}

void InspireHand::open_link() {
  port_.reset(::open(device_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!port_.valid()) link::fail_errno(label(), "open " + device_);
  termios tty{};
  if (::tcgetattr(port_.get(), &tty) != 0) link::fail_errno(label(), device_ + " is not a serial port");
  ::cfmakeraw(&tty);  // 8 data bits, no parity, no echo, no translation of bytes
  tty.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tty.c_cflag |= CLOCAL | CREAD | CS8;
  tty.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tty.c_cc[VMIN] = 0;
  tty.c_cc[VTIME] = 0;
  ::cfsetispeed(&tty, baud_constant(baud_));
  ::cfsetospeed(&tty, baud_constant(baud_));
  if (::tcsetattr(port_.get(), TCSANOW, &tty) != 0) link::fail_errno(label(), "configure " + device_);
  ::tcflush(port_.get(), TCIOFLUSH);
  decoder_.clear();
  ++stats_.connects;
  if (speed_ >= 0) {
    std::array<std::uint16_t, inspire::kFingers> speed;
    speed.fill(static_cast<std::uint16_t>(speed_));
    write_registers(inspire::kSpeedSet, speed, "write SPEED_SET");
  }
  if (force_ >= 0) {
    std::array<std::uint16_t, inspire::kFingers> force;
    force.fill(static_cast<std::uint16_t>(force_));
    write_registers(inspire::kForceSet, force, "write FORCE_SET");
  }
  read_angles();
  const std::uint8_t count[1] = {static_cast<std::uint8_t>(inspire::kFingers)};
  const auto errors = transaction(inspire::kRead, inspire::kError, count, inspire::kFingers, "read ERROR");
  if (std::any_of(errors.begin(), errors.end(), [](std::uint8_t e) { return e != 0; })) {
    // Reported, not fatal: the hand still moves; the codes say which finger stalled/overheated.
    std::fprintf(stderr, "%s: the hand reports error codes %u %u %u %u %u %u\n", label().c_str(), errors[0], errors[1],
                 errors[2], errors[3], errors[4], errors[5]);
  }
}

void InspireHand::close_link() noexcept {
  port_.reset();
  decoder_.clear();
}

std::span<const std::uint8_t> InspireHand::transaction(std::uint8_t command, std::uint16_t address,
                                                       std::span<const std::uint8_t> data, std::size_t reply_size,
                                                       const char* what) {
  // Stale bytes (a late reply to an earlier request) must not answer this one.
  ::tcflush(port_.get(), TCIFLUSH);
  decoder_.clear();
  const std::size_t size = inspire::encode(inspire::kRequestHeader0, inspire::kRequestHeader1, hand_id_, command, address,
                                           data, request_);
  const link::Deadline deadline(reply_timeout_s_);
  link::write_all(port_.get(), std::span(request_).first(size), deadline, label());
  std::array<std::uint8_t, 256> chunk;
  while (true) {
    inspire::FrameDecoder::Result result;
    while ((result = decoder_.next(reply_)) != inspire::FrameDecoder::Result::need_more) {
      if (result == inspire::FrameDecoder::Result::bad_checksum) fail(std::string("reply to ") + what + " has a wrong checksum");
      if (reply_.id != hand_id_ || reply_.command != command || reply_.address != address) continue;  // not ours
      if (reply_.size != reply_size) {
        fail(std::string("reply to ") + what + " carries " + std::to_string(reply_.size) + " bytes, expected " +
             std::to_string(reply_size));
      }
      return std::span(reply_.data).first(reply_.size);
    }
    if (!link::wait_readable(port_.get(), deadline, label())) {
      fail(std::string("no reply to ") + what + " within " + std::to_string(static_cast<int>(reply_timeout_s_ * 1000)) +
           " ms" + (decoder_.skipped_bytes() ? " (" + std::to_string(decoder_.skipped_bytes()) + " bytes of noise)" : ""));
    }
    const std::size_t n = link::read_available(port_.get(), chunk, label());
    decoder_.push(std::span(chunk).first(n));
  }
}

void InspireHand::write_registers(std::uint16_t address, std::span<const std::uint16_t, inspire::kFingers> values,
                                  const char* what) {
  std::array<std::uint8_t, 2 * inspire::kFingers> data;
  for (std::size_t i = 0; i < inspire::kFingers; ++i) {
    data[2 * i] = static_cast<std::uint8_t>(values[i] & 0xFF);
    data[2 * i + 1] = static_cast<std::uint8_t>(values[i] >> 8);
  }
  const auto ack = transaction(inspire::kWrite, address, data, 1, what);
  if (ack[0] != 1) fail(std::string(what) + " was refused by the hand (ack " + std::to_string(ack[0]) + ")");
  ++stats_.writes;
}

void InspireHand::read_angles() {
  const std::uint8_t count[1] = {2 * inspire::kFingers};
  const auto data = transaction(inspire::kRead, inspire::kAngleAct, count, 2 * inspire::kFingers, "read ANGLE_ACT");
  for (std::size_t i = 0; i < inspire::kFingers; ++i) {
    const int raw = data[2 * i] | (data[2 * i + 1] << 8);
    if (raw > inspire::kRawOpen) fail("ANGLE_ACT[" + std::to_string(i) + "] = " + std::to_string(raw) + " is outside 0..1000");
    measured_[i] = static_cast<std::uint16_t>(raw);
  }
  ++stats_.reads;
}

void InspireHand::read_link(std::span<double> q) {
  read_angles();
  for (std::size_t i = 0; i < inspire::kFingers; ++i) q[i] = 1.0 - measured_[i] / static_cast<double>(inspire::kRawOpen);
}

void InspireHand::command_link(std::span<const double> q) {
  std::array<std::uint16_t, inspire::kFingers> raw;
  for (std::size_t i = 0; i < inspire::kFingers; ++i) {
    if (!std::isfinite(q[i])) {
      ++stats_.frames_rejected;
      std::fprintf(stderr, "%s: ANGLE_SET not sent: non-finite value for DOF %zu\n", label().c_str(), i);
      return;
    }
    raw[i] = static_cast<std::uint16_t>(std::lround((1.0 - std::clamp(q[i], 0.0, 1.0)) * inspire::kRawOpen));
  }
  write_registers(inspire::kAngleSet, raw, "write ANGLE_SET");
}

void InspireHand::hold_link() { write_registers(inspire::kAngleSet, measured_, "write ANGLE_SET (hold)"); }

namespace {
const LimbRegistry::Registration registration{
    "inspire", [](const Params& params, const LimbContext& context) -> std::unique_ptr<Limb> {
      return std::make_unique<InspireHand>(params, context);
    }};
}  // namespace

}  // namespace omni::robot
