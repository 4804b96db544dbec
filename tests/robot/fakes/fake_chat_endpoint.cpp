#include "fakes/fake_chat_endpoint.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "fakes/loopback_listener.h"

namespace omni::robot::fakes {

namespace {

struct Client {
  int fd = -1;
  std::string bytes;  // the request read so far
  bool answered = false;
};

// The Content-Length of a request head (0 when absent).
std::size_t content_length(const std::string& head) {
  std::string lower = head;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::size_t at = lower.find("\r\ncontent-length:");
  if (at == std::string::npos) return 0;
  return static_cast<std::size_t>(std::strtoull(lower.c_str() + at + 17, nullptr, 10));
}

std::string http_response(int status, const std::string& reason, const std::string& body) {
  return "HTTP/1.1 " + std::to_string(status) + " " + reason + "\r\nContent-Type: application/json\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
}

std::string completion(const nlohmann::json& message) {
  const nlohmann::json reply = {
      {"id", "chatcmpl-fake"},
      {"object", "chat.completion"},
      {"model", "fake"},
      {"choices", nlohmann::json::array({{{"index", 0}, {"message", message}, {"finish_reason", "stop"}}})}};
  return reply.dump();
}

void send_all(int fd, const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<std::size_t>(n);
  }
}

}  // namespace

FakeChatEndpoint::FakeChatEndpoint() {
  const LoopbackListener listener = listen_on_loopback(0, 8, "fake chat endpoint");
  listen_fd_ = listener.fd;
  port_ = listener.port;
  thread_ = std::thread([this] { serve(); });
}

FakeChatEndpoint::~FakeChatEndpoint() {
  stop_ = true;
  thread_.join();
  ::close(listen_fd_);
}

std::string FakeChatEndpoint::base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

void FakeChatEndpoint::answer(std::string content) {
  std::lock_guard lock(mutex_);
  reply_ = Reply::kAnswer;
  text_ = std::move(content);
}

void FakeChatEndpoint::refuse(std::string text) {
  std::lock_guard lock(mutex_);
  reply_ = Reply::kRefusal;
  text_ = std::move(text);
}

void FakeChatEndpoint::garbage() {
  std::lock_guard lock(mutex_);
  reply_ = Reply::kGarbage;
}

void FakeChatEndpoint::http_error(int status, std::string message) {
  std::lock_guard lock(mutex_);
  reply_ = Reply::kHttpError;
  status_ = status;
  text_ = std::move(message);
}

void FakeChatEndpoint::stall() {
  std::lock_guard lock(mutex_);
  reply_ = Reply::kStall;
}

std::string FakeChatEndpoint::last_request_head() const {
  std::lock_guard lock(mutex_);
  return last_head_;
}

std::string FakeChatEndpoint::last_request_body() const {
  std::lock_guard lock(mutex_);
  return last_body_;
}

std::string FakeChatEndpoint::response_for(const std::string& head) {
  std::lock_guard lock(mutex_);
  if (!head.starts_with("POST /v1/chat/completions ")) {
    return http_response(404, "Not Found", R"({"error": {"message": "no such path"}})");
  }
  switch (reply_) {
    case Reply::kAnswer: return http_response(200, "OK", completion({{"role", "assistant"}, {"content", text_}, {"refusal", nullptr}}));
    case Reply::kRefusal: return http_response(200, "OK", completion({{"role", "assistant"}, {"content", nullptr}, {"refusal", text_}}));
    case Reply::kGarbage: return http_response(200, "OK", "<html><body>502 Bad Gateway</body></html>");
    case Reply::kHttpError:
      return http_response(status_, "Error", nlohmann::json({{"error", {{"message", text_}, {"type", "server_error"}}}}).dump());
    case Reply::kStall: break;
  }
  return "";
}

void FakeChatEndpoint::serve() {
  std::vector<Client> clients;
  while (!stop_) {
    std::erase_if(clients, [](const Client& c) { return c.fd < 0; });
    std::vector<pollfd> entries{{listen_fd_, POLLIN, 0}};
    for (const Client& c : clients) entries.push_back({c.fd, POLLIN, 0});
    ::poll(entries.data(), entries.size(), 20);
    if (entries[0].revents & POLLIN) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) clients.push_back({fd, {}, false});
    }
    for (std::size_t i = 1; i < entries.size(); ++i) {
      if (!(entries[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Client& c = clients[i - 1];
      char bytes[8192];
      const ssize_t n = ::recv(c.fd, bytes, sizeof bytes, 0);
      if (n <= 0) {
        ::close(c.fd);
        c.fd = -1;
        continue;
      }
      if (c.answered) continue;  // a stalled request: read and ignore
      c.bytes.append(bytes, static_cast<std::size_t>(n));
      const std::size_t end = c.bytes.find("\r\n\r\n");
      if (end == std::string::npos) continue;
      const std::string head = c.bytes.substr(0, end);
      if (c.bytes.size() < end + 4 + content_length(head)) continue;
      {
        std::lock_guard lock(mutex_);
        last_head_ = head;
        last_body_ = c.bytes.substr(end + 4);
      }
      ++requests_;
      c.answered = true;
      const std::string response = response_for(head);
      if (response.empty()) continue;  // stall: the connection stays open, unanswered
      send_all(c.fd, response);
      ::close(c.fd);
      c.fd = -1;
    }
  }
  for (const Client& c : clients) {
    if (c.fd >= 0) ::close(c.fd);
  }
}

}  // namespace omni::robot::fakes
