// A fake Realman arm controller for tests and for trying omni-robot by hand: a TCP server
// on 127.0.0.1 (ephemeral port unless one is asked for) served by its own thread, speaking
// the controller's JSON protocol as the driver expects it. It parses every request with
// nlohmann::json (an independent parser from the driver's), insists on the "\r\n"
// terminator, keeps the joint targets, and enforces the streaming rule: a movej_canfd frame
// that moves any joint more than 10 deg from the previous target is rejected (the targets
// stay), counted, and answered with an error report.
//
// Faults (switch them at any time): drop_link() closes the current connection;
// refuse_connections() accepts and closes at once; stall() stops answering (requests are
// still read); garbage() answers every request with bytes that are not JSON;
// set_arm_error() reports a controller error code in the state; split_replies() writes every
// reply in two send() calls on a socket with Nagle's algorithm on (as a controller may), so
// the second half waits for the driver's ACK of the first.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace omni::robot::fakes {

class FakeRealmanController {
 public:
  struct Options {
    std::size_t dof = 7;
    int port = 0;                        // 0: an ephemeral port
    std::vector<std::int64_t> joints;    // initial joint angles, 0.001 deg (default all 0)
    std::int64_t max_step_wire = 10000;  // 10 deg between frames
  };

  FakeRealmanController() : FakeRealmanController(Options{}) {}
  explicit FakeRealmanController(Options options);
  ~FakeRealmanController();
  FakeRealmanController(const FakeRealmanController&) = delete;
  FakeRealmanController& operator=(const FakeRealmanController&) = delete;

  int port() const { return port_; }

  void drop_link() { drop_requested_ = true; }
  void refuse_connections(bool on) { refusing_ = on; }
  void stall(bool on) { stalled_ = on; }
  void garbage(bool on) { garbage_ = on; }
  void split_replies(bool on) { split_ = on; }
  void set_arm_error(std::int64_t code) { arm_error_ = code; }

  std::vector<std::int64_t> joints() const;
  void set_joints(std::vector<std::int64_t> joints);
  std::uint64_t frames_accepted() const { return frames_accepted_; }
  std::uint64_t violations() const { return violations_; }
  std::uint64_t state_requests() const { return state_requests_; }
  std::uint64_t connections() const { return connections_; }
  std::uint64_t refused() const { return refused_; }
  std::uint64_t malformed_requests() const { return malformed_; }
  std::uint64_t push_datagrams() const { return push_datagrams_; }
  bool pushing() const { return push_port_ != 0; }
  std::string last_violation() const;
  std::string last_malformed() const;

 private:
  void serve();
  void handle_line(int client, const std::string& line);
  void reply(int client, const std::string& text);
  void push_state();

  Options options_;
  int listen_fd_ = -1, udp_fd_ = -1, wake_[2] = {-1, -1};
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false}, drop_requested_{false}, refusing_{false}, stalled_{false}, garbage_{false},
      split_{false};
  std::atomic<std::int64_t> arm_error_{0};
  std::atomic<std::uint64_t> frames_accepted_{0}, violations_{0}, state_requests_{0}, connections_{0}, refused_{0}, malformed_{0},
      push_datagrams_{0};
  mutable std::mutex mutex_;  // joints_, texts, push settings
  std::vector<std::int64_t> joints_;
  std::string last_violation_, last_malformed_;
  std::atomic<int> push_port_{0};
  int push_period_ms_ = 5;
  std::string push_ip_;
};

}  // namespace omni::robot::fakes
