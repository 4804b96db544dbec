#include "drivers/link_io.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace omni::robot::link {

namespace {

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string label(std::string_view who) { return std::string(who); }

// send() with MSG_NOSIGNAL on sockets, so a link the peer closed is an EPIPE error (a
// LinkError) and not a SIGPIPE that kills the app; write() on everything else (serial).
ssize_t write_some(int fd, const std::uint8_t* data, std::size_t size) {
  const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
  if (n >= 0 || errno != ENOTSOCK) return n;
  return ::write(fd, data, size);
}

sockaddr_in ipv4_address(const std::string& host, int port, std::string_view who) {
  if (port < 0 || port > 65535) throw LinkError(label(who) + ": port " + std::to_string(port) + " is out of range");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  if (host.empty()) {
    address.sin_addr.s_addr = htonl(INADDR_ANY);
    return address;
  }
  if (inet_pton(AF_INET, host.c_str(), &address.sin_addr) == 1) return address;
  // A host name: resolve it once (the robot's controllers have fixed addresses in practice).
  addrinfo hints{};
  hints.ai_family = AF_INET;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) throw LinkError(label(who) + ": cannot resolve host '" + host + "': " + gai_strerror(rc));
  address.sin_addr = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
  freeaddrinfo(found);
  return address;
}

}  // namespace

FileDescriptor& FileDescriptor::operator=(FileDescriptor&& other) noexcept {
  if (this != &other) reset(other.release());
  return *this;
}

int FileDescriptor::release() noexcept {
  const int fd = fd_;
  fd_ = -1;
  return fd;
}

void FileDescriptor::reset(int fd) noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

Deadline::Deadline(double timeout_s)
    : end_ns_(monotonic_ns() + static_cast<std::int64_t>((timeout_s > 0 ? timeout_s : 0) * 1e9)) {}

int Deadline::remaining_ms() const {
  const std::int64_t left = end_ns_ - monotonic_ns();
  if (left <= 0) return 0;
  return static_cast<int>((left + 999'999) / 1'000'000);  // round up: never spin on 0
}

void fail_errno(std::string_view who, std::string_view what) {
  const int error = errno;
  throw LinkError(label(who) + ": " + std::string(what) + ": " + std::strerror(error));
}

bool wait_readable(int fd, const Deadline& deadline, std::string_view who) {
  while (true) {
    pollfd entry{fd, POLLIN, 0};
    const int rc = ::poll(&entry, 1, deadline.remaining_ms());
    if (rc > 0) {
      if (entry.revents & POLLNVAL) throw LinkError(label(who) + ": the link is closed");
      return true;  // POLLIN, POLLHUP, POLLERR: the read reports which
    }
    if (rc == 0) return false;
    if (errno != EINTR) fail_errno(who, "poll");
  }
}

std::size_t read_available(int fd, std::span<std::uint8_t> buffer, std::string_view who) {
  if (buffer.empty()) return 0;
  while (true) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) throw LinkError(label(who) + ": the device closed the link");
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    if (errno == EINTR) continue;
    fail_errno(who, "read");
  }
}

void write_all(int fd, std::span<const std::uint8_t> bytes, const Deadline& deadline, std::string_view who) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write_some(fd, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) fail_errno(who, "write");
    pollfd entry{fd, POLLOUT, 0};
    const int rc = ::poll(&entry, 1, deadline.remaining_ms());
    if (rc == 0) throw LinkError(label(who) + ": write timed out (" + std::to_string(done) + " of " + std::to_string(bytes.size()) + " bytes sent)");
    if (rc < 0 && errno != EINTR) fail_errno(who, "poll");
    if (rc > 0 && (entry.revents & (POLLERR | POLLHUP | POLLNVAL))) throw LinkError(label(who) + ": the link went down while writing");
  }
}

FileDescriptor tcp_connect(const std::string& host, int port, double timeout_s, std::string_view who) {
  const sockaddr_in address = ipv4_address(host, port, who);
  FileDescriptor socket_fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!socket_fd.valid()) fail_errno(who, "socket");
  const int one = 1;
  ::setsockopt(socket_fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (::connect(socket_fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    if (errno != EINPROGRESS) fail_errno(who, "connect to " + host + ":" + std::to_string(port));
    const Deadline deadline(timeout_s);
    pollfd entry{socket_fd.get(), POLLOUT, 0};
    int rc;
    while ((rc = ::poll(&entry, 1, deadline.remaining_ms())) < 0 && errno == EINTR) {
    }
    if (rc == 0) throw LinkError(label(who) + ": connect to " + host + ":" + std::to_string(port) + " timed out");
    if (rc < 0) fail_errno(who, "poll");
    int error = 0;
    socklen_t length = sizeof error;
    ::getsockopt(socket_fd.get(), SOL_SOCKET, SO_ERROR, &error, &length);
    if (error != 0) {
      errno = error;
      fail_errno(who, "connect to " + host + ":" + std::to_string(port));
    }
  }
  return socket_fd;
}

FileDescriptor udp_bind(const std::string& host, int port, std::string_view who) {
  const sockaddr_in address = ipv4_address(host, port, who);
  FileDescriptor socket_fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!socket_fd.valid()) fail_errno(who, "socket");
  const int one = 1;
  ::setsockopt(socket_fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(socket_fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    fail_errno(who, "bind UDP port " + std::to_string(port));
  }
  return socket_fd;
}

int local_port(int fd) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return -1;
  return ntohs(address.sin_port);
}

std::uint32_t peer_address(int fd) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return 0;
  return address.sin_addr.s_addr;
}

void quick_ack(int fd) noexcept {
  const int on = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_QUICKACK, &on, sizeof on);
}

std::string local_address(int fd) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return "";
  char text[INET_ADDRSTRLEN] = {};
  return inet_ntop(AF_INET, &address.sin_addr, text, sizeof text) ? std::string(text) : std::string();
}

std::string printable(std::span<const std::uint8_t> bytes, std::size_t limit) {
  static const char* const kHex = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < bytes.size() && i < limit; ++i) {
    const std::uint8_t c = bytes[i];
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (bytes.size() > limit) out += "...";
  return out;
}

}  // namespace omni::robot::link
