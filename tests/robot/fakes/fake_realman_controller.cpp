#include "fakes/fake_realman_controller.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "fakes/loopback_listener.h"

namespace omni::robot::fakes {

namespace {

// Joint error "position command step warning" (0x4000) of the Realman joint error table
// (develop.realman-robotics.com, ROS driver description): what the fake reports for a
// frame it rejects. How the real controller reports it over JSON is not documented.
constexpr std::int64_t kStepWarning = 0x4000;

sockaddr_in loopback(int port) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return address;
}

}  // namespace

FakeRealmanController::FakeRealmanController(Options options) : options_(std::move(options)) {
  joints_ = options_.joints.empty() ? std::vector<std::int64_t>(options_.dof, 0) : options_.joints;
  if (joints_.size() != options_.dof) throw std::invalid_argument("fake realman: initial joints do not match dof");
  const LoopbackListener listener = listen_on_loopback(options_.port, 4, "fake realman");
  listen_fd_ = listener.fd;
  port_ = listener.port;
  udp_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (::pipe(wake_) != 0) throw std::runtime_error("fake realman: pipe");
  thread_ = std::thread([this] { serve(); });
}

FakeRealmanController::~FakeRealmanController() {
  stop_ = true;
  const char byte = 0;
  [[maybe_unused]] const ssize_t n = ::write(wake_[1], &byte, 1);
  thread_.join();
  ::close(listen_fd_);
  ::close(udp_fd_);
  ::close(wake_[0]);
  ::close(wake_[1]);
}

std::vector<std::int64_t> FakeRealmanController::joints() const {
  std::lock_guard lock(mutex_);
  return joints_;
}

void FakeRealmanController::set_joints(std::vector<std::int64_t> joints) {
  std::lock_guard lock(mutex_);
  joints_ = std::move(joints);
}

std::string FakeRealmanController::last_violation() const {
  std::lock_guard lock(mutex_);
  return last_violation_;
}

std::string FakeRealmanController::last_malformed() const {
  std::lock_guard lock(mutex_);
  return last_malformed_;
}

void FakeRealmanController::reply(int client, const std::string& text) {
  // A test fake: a short blocking send is fine (the driver reads promptly).
  const std::size_t first = split_ ? text.size() / 2 : text.size();
  [[maybe_unused]] ssize_t n = ::send(client, text.data(), first, MSG_NOSIGNAL);
  if (first < text.size()) n = ::send(client, text.data() + first, text.size() - first, MSG_NOSIGNAL);
}

void FakeRealmanController::push_state() {
  nlohmann::json message;
  {
    std::lock_guard lock(mutex_);
    message["joint_status"] = {{"joint_position", joints_}, {"joint_err_code", std::vector<int>(joints_.size(), 0)}};
  }
  message["arm_err"] = arm_error_.load();
  message["sys_err"] = 0;
  const std::string text = message.dump();
  sockaddr_in address = loopback(push_port_);
  if (::sendto(udp_fd_, text.data(), text.size(), 0, reinterpret_cast<sockaddr*>(&address), sizeof address) > 0) ++push_datagrams_;
}

void FakeRealmanController::handle_line(int client, const std::string& line) {
  const nlohmann::json request = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded() || !request.is_object() || !request.contains("command") || !request["command"].is_string()) {
    ++malformed_;
    std::lock_guard lock(mutex_);
    last_malformed_ = line;
    return;
  }
  if (stalled_) return;
  if (garbage_) {
    reply(client, std::string("\x07garbage\xff{\"state\":", 17) + "\r\n");
    return;
  }
  const std::string command = request["command"];
  if (command == "get_current_arm_state") {
    ++state_requests_;
    nlohmann::json state;
    {
      std::lock_guard lock(mutex_);
      state["state"] = "current_arm_state";
      state["arm_state"] = {{"joint", joints_}, {"pose", {0, 0, 0, 0, 0, 0}}, {"arm_err", arm_error_.load()}, {"sys_err", 0}};
    }
    reply(client, state.dump() + "\r\n");
  } else if (command == "movej_canfd") {
    const nlohmann::json& joint = request.value("joint", nlohmann::json());
    bool well_formed = joint.is_array() && joint.size() == options_.dof && request.contains("follow") && request["follow"].is_boolean();
    for (const auto& value : joint) well_formed = well_formed && value.is_number_integer();
    if (!well_formed) {
      ++malformed_;
      std::lock_guard lock(mutex_);
      last_malformed_ = line;
      return;
    }
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < options_.dof; ++i) {
      const std::int64_t step = joint[i].get<std::int64_t>() - joints_[i];
      if (step > options_.max_step_wire || step < -options_.max_step_wire) {
        ++violations_;
        last_violation_ = "joint " + std::to_string(i) + " step " + std::to_string(step) + " (0.001 deg): " + line;
        reply(client, nlohmann::json{{"command", "movej_canfd"}, {"receive_state", false}, {"arm_err", kStepWarning}}.dump() + "\r\n");
        return;
      }
    }
    for (std::size_t i = 0; i < options_.dof; ++i) joints_[i] = joint[i].get<std::int64_t>();
    ++frames_accepted_;  // accepted frames are not answered (the driver streams)
  } else if (command == "set_realtime_push") {
    const bool enable = request.value("enable", false);
    {
      std::lock_guard lock(mutex_);
      push_period_ms_ = 5 * std::max(1, request.value("cycle", 1));
      push_ip_ = request.value("ip", "127.0.0.1");
    }
    push_port_ = enable ? request.value("port", 8089) : 0;
    reply(client, nlohmann::json{{"command", "set_realtime_push"}, {"state", true}}.dump() + "\r\n");
  } else {
    reply(client, nlohmann::json{{"command", command}, {"receive_state", false}}.dump() + "\r\n");
  }
}

void FakeRealmanController::serve() {
  int client = -1;
  std::string pending;
  auto next_push = std::chrono::steady_clock::now();
  while (!stop_) {
    if (drop_requested_.exchange(false) && client >= 0) {
      ::close(client);
      client = -1;
      pending.clear();
    }
    pollfd entries[3] = {{wake_[0], POLLIN, 0}, {listen_fd_, POLLIN, 0}, {client, POLLIN, 0}};
    ::poll(entries, client >= 0 ? 3 : 2, 2);
    if (push_port_ != 0 && std::chrono::steady_clock::now() >= next_push) {
      push_state();
      int period;
      {
        std::lock_guard lock(mutex_);
        period = push_period_ms_;
      }
      next_push = std::chrono::steady_clock::now() + std::chrono::milliseconds(period);
    }
    if (entries[1].revents & POLLIN) {
      const int accepted = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (accepted >= 0) {
        if (refusing_) {
          ::close(accepted);
          ++refused_;
        } else {
          if (client >= 0) ::close(client);  // one client at a time: a reconnect replaces the old link
          client = accepted;
          pending.clear();
          push_port_ = 0;
          ++connections_;
        }
      }
    }
    if (client >= 0 && (entries[2].revents & (POLLIN | POLLHUP | POLLERR))) {
      char buffer[4096];
      const ssize_t n = ::recv(client, buffer, sizeof buffer, 0);
      if (n <= 0) {
        ::close(client);
        client = -1;
        pending.clear();
        continue;
      }
      pending.append(buffer, static_cast<std::size_t>(n));
      std::size_t end;
      while ((end = pending.find("\r\n")) != std::string::npos) {
        handle_line(client, pending.substr(0, end));
        pending.erase(0, end + 2);
      }
      if (pending.size() > 65536) {  // no terminator in sight: not our protocol
        ++malformed_;
        pending.clear();
      }
    }
  }
  if (client >= 0) ::close(client);
}

}  // namespace omni::robot::fakes
