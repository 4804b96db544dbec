#include "fakes/fake_mjpeg_camera.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "fakes/loopback_listener.h"

namespace omni::robot::fakes {

namespace {

constexpr char kBoundary[] = "omniframe";

struct Client {
  int fd = -1;
  std::string request;  // read until the blank line that ends the HTTP request head
  bool streaming = false;
};

// Sends all of `bytes` at once or reports that the client cannot keep up.
bool send_whole(int fd, const std::string& bytes) {
  const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  return n == static_cast<ssize_t>(bytes.size());
}

std::string jpeg_part(int width, int height, std::uint64_t index) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(255 * x / width, 255 * y / height, 128);
  }
  const int bar = static_cast<int>(index % static_cast<std::uint64_t>(width));
  cv::rectangle(image, cv::Rect(bar, 0, 4, height), cv::Scalar(255, 255, 255), cv::FILLED);
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
  return "--" + std::string(kBoundary) + "\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(jpeg.size()) +
         "\r\n\r\n" + std::string(jpeg.begin(), jpeg.end()) + "\r\n";
}

}  // namespace

FakeMjpegCamera::FakeMjpegCamera(Options options) : options_(options) {
  if (options_.width < 16 || options_.height < 16 || !(options_.fps > 0)) {
    throw std::invalid_argument("fake mjpeg camera: bad size or rate");
  }
  const LoopbackListener listener = listen_on_loopback(options_.port, 4, "fake mjpeg camera");
  listen_fd_ = listener.fd;
  port_ = listener.port;
  thread_ = std::thread([this] { serve(); });
}

FakeMjpegCamera::~FakeMjpegCamera() {
  stop_ = true;
  thread_.join();
  ::close(listen_fd_);
}

std::string FakeMjpegCamera::url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/stream.mjpg"; }

void FakeMjpegCamera::serve() {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.fps));
  const std::string head = "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=" + std::string(kBoundary) +
                           "\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n";
  std::vector<Client> clients;
  auto next_frame = Clock::now();
  std::uint64_t index = 0;
  const auto close_client = [](Client& c) {
    ::close(c.fd);
    c.fd = -1;
  };
  while (!stop_) {
    if (drop_requested_.exchange(false)) {
      for (Client& c : clients) close_client(c);
    }
    std::erase_if(clients, [](const Client& c) { return c.fd < 0; });

    std::vector<pollfd> entries{{listen_fd_, POLLIN, 0}};
    for (const Client& c : clients) entries.push_back({c.fd, POLLIN, 0});
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_frame - Clock::now()).count();
    ::poll(entries.data(), entries.size(), static_cast<int>(std::clamp<long long>(wait, 0, 100)));

    if (entries[0].revents & POLLIN) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) {
        const int buffer = 1 << 18;
        ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &buffer, sizeof buffer);
        clients.push_back({fd, {}, false});
        ++connections_;
      }
    }
    for (std::size_t i = 1; i < entries.size(); ++i) {
      if (!(entries[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Client& c = clients[i - 1];
      char bytes[2048];
      const ssize_t n = ::recv(c.fd, bytes, sizeof bytes, 0);
      if (n <= 0) {
        close_client(c);
        continue;
      }
      if (c.streaming) continue;  // a client talks only to ask for the stream
      c.request.append(bytes, static_cast<std::size_t>(n));
      if (c.request.find("\r\n\r\n") != std::string::npos) {
        c.streaming = true;
        if (!send_whole(c.fd, head)) close_client(c);
      } else if (c.request.size() > 16384) {
        close_client(c);  // not an HTTP request
      }
    }

    if (Clock::now() < next_frame) continue;
    next_frame += period;
    if (Clock::now() > next_frame + period) next_frame = Clock::now() + period;  // fell behind: no burst
    if (stalled_) continue;
    const std::string part = jpeg_part(options_.width, options_.height, index++);
    for (Client& c : clients) {
      if (c.fd < 0 || !c.streaming) continue;
      if (send_whole(c.fd, part)) {
        ++frames_sent_;
      } else {
        close_client(c);
      }
    }
  }
  for (Client& c : clients) {
    if (c.fd >= 0) ::close(c.fd);
  }
}

}  // namespace omni::robot::fakes
