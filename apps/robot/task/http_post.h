// One HTTP(S) POST through libcurl, as the openai backend talks to its endpoint: a body, the
// request headers, one time limit for the whole exchange (connecting included), and the
// status and body of the answer (capped in size: the other end is untrusted). It prints
// nothing and no error it returns quotes a header (a header may carry an API key).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace omni::robot {

struct HttpResult {
  std::string error;  // why no answer came (timeout, refused connection, TLS, too large); empty: one came
  long status = 0;    // the HTTP status of the answer
  std::string body;
};

HttpResult http_post(const std::string& url, const std::vector<std::string>& headers, const std::string& body,
                     double timeout_s, std::size_t max_answer_bytes);

}  // namespace omni::robot
