// The listening socket of the fakes that serve over TCP (the Realman controller, the network
// camera, the chat endpoint): 127.0.0.1 only, so a test never listens on the network.
#pragma once

#include <string>

namespace omni::robot::fakes {

struct LoopbackListener {
  int fd = -1;
  int port = 0;  // the one bound (the ephemeral one when 0 was asked for)
};

// Listens on 127.0.0.1:port (0: an ephemeral port) with SO_REUSEADDR. Throws
// std::runtime_error "<who>: cannot listen on 127.0.0.1:<port>".
LoopbackListener listen_on_loopback(int port, int backlog, const std::string& who);

}  // namespace omni::robot::fakes
