// Plain POSIX I/O for the device links (TCP, UDP, serial, CAN sockets): an owned file
// descriptor, and reads/writes that wait with poll() against a deadline, so no device call
// blocks longer than its timeout. Every failure is a LinkError whose message starts with the
// device label ("right_arm (realman 192.168.1.18:8080): ...").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "robot/limb.h"

namespace omni::robot::link {

// Owns one file descriptor; closes it on destruction or reset.
class FileDescriptor {
 public:
  FileDescriptor() = default;
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(FileDescriptor&& other) noexcept : fd_(other.release()) {}
  FileDescriptor& operator=(FileDescriptor&& other) noexcept;
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() { reset(); }

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int release() noexcept;
  void reset(int fd = -1) noexcept;

 private:
  int fd_ = -1;
};

// A point on CLOCK_MONOTONIC some milliseconds ahead (I/O timeouts are wall time whatever
// clock the loop runs on: a device answers in real time).
class Deadline {
 public:
  explicit Deadline(double timeout_s);
  // Milliseconds left for poll(), 0 once passed.
  int remaining_ms() const;
  bool expired() const { return remaining_ms() == 0; }

 private:
  std::int64_t end_ns_;
};

// Throws LinkError("<who>: <what>: <strerror(errno)>").
[[noreturn]] void fail_errno(std::string_view who, std::string_view what);

// Waits until `fd` is readable; false when the deadline passes first. A hang-up with nothing
// left to read is reported as readable (the read then sees the end of the stream).
bool wait_readable(int fd, const Deadline& deadline, std::string_view who);

// Reads what is available now from a non-blocking fd: the byte count (0: nothing yet).
// Throws LinkError when the peer closed the link or the read failed.
std::size_t read_available(int fd, std::span<std::uint8_t> buffer, std::string_view who);

// Writes every byte before the deadline (partial writes are continued). Throws LinkError.
void write_all(int fd, std::span<const std::uint8_t> bytes, const Deadline& deadline, std::string_view who);
inline void write_all(int fd, std::string_view text, const Deadline& deadline, std::string_view who) {
  write_all(fd, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), deadline, who);
}

// A connected, non-blocking TCP socket (TCP_NODELAY: one command per segment, no batching).
FileDescriptor tcp_connect(const std::string& host, int port, double timeout_s, std::string_view who);
// A non-blocking UDP socket bound to host:port ("" = any address; port 0 = ephemeral).
FileDescriptor udp_bind(const std::string& host, int port, std::string_view who);
// The port a socket is bound to, and the local address of a connected socket ("a.b.c.d").
int local_port(int fd);
std::string local_address(int fd);
// The connected peer's IPv4 address (network byte order; 0 if unknown).
std::uint32_t peer_address(int fd);
// Acknowledge received TCP data at once (TCP_QUICKACK, which Linux clears again after a
// while): a peer that writes one reply in two segments with Nagle's algorithm on waits for
// our ACK before sending the second, and a delayed ACK (~40 ms) would stall a 100 Hz stream.
void quick_ack(int fd) noexcept;

// Printable form of untrusted bytes for an error message: at most `limit` bytes, anything
// outside printable ASCII as \xNN.
std::string printable(std::span<const std::uint8_t> bytes, std::size_t limit = 48);
inline std::string printable(std::string_view text, std::size_t limit = 48) {
  return printable(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), limit);
}

}  // namespace omni::robot::link
