// The Inspire hand's frame decoder on a hostile serial stream, arriving in pieces whose size
// the first byte picks: every frame it cuts out must be one it could have encoded.
#include <algorithm>
#include <array>
#include <span>

#include "drivers/inspire_hand.h"
#include "fuzz_target.h"

using namespace omni::robot::inspire;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 32;
  std::span<const std::uint8_t> stream(data + 1, size - 1);
  FrameDecoder decoder(kReplyHeader0, kReplyHeader1);
  Frame frame;
  std::array<std::uint8_t, kMaxFrame> encoded{};
  while (!stream.empty()) {
    const std::size_t n = std::min(piece, stream.size());
    decoder.push(stream.first(n));
    stream = stream.subspan(n);
    for (FrameDecoder::Result r; (r = decoder.next(frame)) != FrameDecoder::Result::need_more;) {
      if (r != FrameDecoder::Result::frame) continue;
      if (frame.size > kMaxData) __builtin_trap();
      // A decoded frame re-encodes to a frame the decoder accepts: the round trip is exact.
      const std::size_t bytes = encode(kReplyHeader0, kReplyHeader1, frame.id, frame.command, frame.address,
                                       std::span(frame.data).first(frame.size), encoded);
      FrameDecoder again(kReplyHeader0, kReplyHeader1);
      again.push(std::span(encoded).first(bytes));
      Frame copy;
      if (again.next(copy) != FrameDecoder::Result::frame || copy.size != frame.size || copy.id != frame.id ||
          copy.command != frame.command || copy.address != frame.address ||
          !std::equal(copy.data.begin(), copy.data.begin() + copy.size, frame.data.begin())) {
        __builtin_trap();
      }
    }
  }
  return 0;
}
