// A fake network camera for tests and for trying omni-robot by hand: an HTTP server on
// 127.0.0.1 (ephemeral port unless one is asked for) served by its own thread, streaming
// MJPEG as mjpg-streamer and IP cameras do (one response, multipart/x-mixed-replace, a JPEG
// per part) at `fps` to every client, at any path. Frame i is a colour gradient with a bar
// at column i mod width, so consecutive frames differ.
//
// Faults (switch them at any time): stall() keeps the connections open and sends nothing
// (a camera whose pipeline hung); drop_clients() closes every connection (a camera that
// rebooted or was unplugged); new connections are served as before. A client that does not
// keep up (its socket buffer full) is dropped, as streamers drop slow clients.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

namespace omni::robot::fakes {

class FakeMjpegCamera {
 public:
  struct Options {
    int port = 0;  // 0: an ephemeral port
    int width = 160, height = 120;
    double fps = 30;
  };

  FakeMjpegCamera() : FakeMjpegCamera(Options{}) {}
  explicit FakeMjpegCamera(Options options);
  ~FakeMjpegCamera();
  FakeMjpegCamera(const FakeMjpegCamera&) = delete;
  FakeMjpegCamera& operator=(const FakeMjpegCamera&) = delete;

  int port() const { return port_; }
  // http://127.0.0.1:<port>/stream.mjpg
  std::string url() const;

  void stall(bool on) { stalled_ = on; }
  void drop_clients() { drop_requested_ = true; }

  std::uint64_t connections() const { return connections_; }
  std::uint64_t frames_sent() const { return frames_sent_; }

 private:
  void serve();

  Options options_;
  int listen_fd_ = -1, port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false}, stalled_{false}, drop_requested_{false};
  std::atomic<std::uint64_t> connections_{0}, frames_sent_{0};
};

}  // namespace omni::robot::fakes
