#include "task/http_post.h"

#include <curl/curl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace omni::robot {

namespace {

struct Sink {
  std::string* body;
  std::size_t limit;
  bool overflowed = false;
};

std::size_t append(char* data, std::size_t size, std::size_t count, void* user) {
  Sink& sink = *static_cast<Sink*>(user);
  const std::size_t bytes = size * count;
  if (sink.body->size() + bytes > sink.limit) {
    sink.overflowed = true;
    return 0;  // libcurl ends the transfer with CURLE_WRITE_ERROR
  }
  sink.body->append(data, bytes);
  return bytes;
}

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", s);
  return text;
}

}  // namespace

HttpResult http_post(const std::string& url, const std::vector<std::string>& headers, const std::string& body,
                     double timeout_s, std::size_t max_answer_bytes) {
  static const CURLcode global_init = curl_global_init(CURL_GLOBAL_DEFAULT);  // once, before any handle
  HttpResult result;
  if (global_init != CURLE_OK) {
    result.error = std::string("libcurl does not start: ") + curl_easy_strerror(global_init);
    return result;
  }
  const std::unique_ptr<CURL, decltype(&curl_easy_cleanup)> curl(curl_easy_init(), curl_easy_cleanup);
  if (!curl) {
    result.error = "libcurl cannot make a handle";
    return result;
  }
  std::unique_ptr<curl_slist, decltype(&curl_slist_free_all)> list(nullptr, curl_slist_free_all);
  for (const std::string& header : headers) {
    curl_slist* grown = curl_slist_append(list.get(), header.c_str());
    if (!grown) {
      result.error = "libcurl cannot hold the request headers";
      return result;
    }
    list.release();
    list.reset(grown);
  }
  Sink sink{&result.body, max_answer_bytes};
  char details[CURL_ERROR_SIZE] = {};
  const long timeout_ms = std::max(1L, std::lround(timeout_s * 1000.0));
  CURL* h = curl.get();
  curl_easy_setopt(h, CURLOPT_URL, url.c_str());
  curl_easy_setopt(h, CURLOPT_POST, 1L);
  curl_easy_setopt(h, CURLOPT_POSTFIELDS, body.data());
  curl_easy_setopt(h, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  curl_easy_setopt(h, CURLOPT_HTTPHEADER, list.get());
  curl_easy_setopt(h, CURLOPT_TIMEOUT_MS, timeout_ms);
  curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS, timeout_ms);
  curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);  // no SIGALRM for the timeouts: other threads may run
  curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, append);
  curl_easy_setopt(h, CURLOPT_WRITEDATA, &sink);
  curl_easy_setopt(h, CURLOPT_ERRORBUFFER, details);
  curl_easy_setopt(h, CURLOPT_PROTOCOLS_STR, "http,https");
  const CURLcode code = curl_easy_perform(h);
  if (code == CURLE_OK) {
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &result.status);
    return result;
  }
  if (sink.overflowed) {
    result.error = "the answer is larger than " + std::to_string(max_answer_bytes) + " bytes";
  } else if (code == CURLE_OPERATION_TIMEDOUT) {
    result.error = "no answer within " + seconds_text(timeout_s) + " s";
  } else {
    result.error = std::string(curl_easy_strerror(code)) + (details[0] ? std::string(": ") + details : std::string());
  }
  result.body.clear();
  return result;
}

}  // namespace omni::robot
