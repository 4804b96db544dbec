// A fake OpenAI-compatible chat-completions endpoint for the task interpreter's tests: an
// HTTP/1.1 server on 127.0.0.1 (an ephemeral port) served by its own thread. A POST to
// /v1/chat/completions gets the reply the test chose last; any other path a 404. Each
// request is kept (head and body) for the test to inspect; every answer closes its
// connection.
//
// Replies (switch them at any time): answer(content) a completion whose
// choices[0].message.content is `content` (the model's JSON, or anything else); refuse(text)
// a completion whose message carries a refusal; garbage() a 200 whose body is not JSON;
// http_error(status, message) that status with an OpenAI-style {"error": {"message"}} body;
// stall() reads the request and never answers (the connection stays open until the fake ends).
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace omni::robot::fakes {

class FakeChatEndpoint {
 public:
  FakeChatEndpoint();
  ~FakeChatEndpoint();
  FakeChatEndpoint(const FakeChatEndpoint&) = delete;
  FakeChatEndpoint& operator=(const FakeChatEndpoint&) = delete;

  int port() const { return port_; }
  // http://127.0.0.1:<port>/v1 (the backend's base_url)
  std::string base_url() const;

  void answer(std::string content);
  void refuse(std::string text);
  void garbage();
  void http_error(int status, std::string message);
  void stall();

  std::uint64_t requests() const { return requests_; }
  std::string last_request_head() const;  // the request line and headers
  std::string last_request_body() const;

 private:
  enum class Reply { kAnswer, kRefusal, kGarbage, kHttpError, kStall };
  void serve();
  // The whole HTTP response for one request, or "" to stay silent.
  std::string response_for(const std::string& head);

  int listen_fd_ = -1, port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> requests_{0};
  mutable std::mutex mutex_;  // everything below
  Reply reply_ = Reply::kGarbage;
  std::string text_;  // the content, refusal or error message
  int status_ = 500;
  std::string last_head_, last_body_;
};

}  // namespace omni::robot::fakes
