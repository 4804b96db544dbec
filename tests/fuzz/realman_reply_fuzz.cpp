// The Realman driver's receive path on hostile bytes: the TCP stream cut into reads of a
// size the first byte picks, framed by LineBuffer, each line through parse_reply (the JSON
// scanner, then the message's fields), as the driver reads replies and UDP pushes.
#include <algorithm>
#include <cstring>

#include "drivers/realman_arm.h"
#include "fuzz_target.h"

using namespace omni::robot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t read_size = 1 + data[0] % 64;
  ++data, --size;
  realman::LineBuffer lines;
  while (size > 0) {
    if (lines.jammed()) lines.clear();  // the driver drops such a link
    const auto space = lines.space();
    const std::size_t n = std::min({read_size, size, space.size()});
    std::memcpy(space.data(), data, n);
    lines.commit(n);
    data += n, size -= n;
    while (const auto line = lines.next_line()) {
      try {
        const realman::Reply reply = realman::parse_reply(*line, "fuzz");
        if (reply.joints > realman::kMaxJoints) __builtin_trap();
      } catch (const LinkError&) {
      }
    }
  }
  return 0;
}
