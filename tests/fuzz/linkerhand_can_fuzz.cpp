// The LinkerHand L10 driver on a hostile CAN bus: the real driver (connect, read, command,
// reconnect after a failure) over a transport whose received frames are the input, 16 bytes
// each (can_id, dlc, data). A LinkError is the only way to say no; every position it reads
// is a normalized hand value in [0, 1].
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstring>
#include <memory>

#include "core/clock.h"
#include "drivers/linkerhand_l10.h"
#include "fuzz_target.h"

using namespace omni::robot;

namespace {

class InputBus final : public linkerhand::CanTransport {
 public:
  InputBus(const std::uint8_t*& data, std::size_t& size) : data_(data), size_(size) {}
  void send(const can_frame&) override {}
  bool receive(can_frame& frame, const link::Deadline&) override {
    if (size_ < 16) return false;  // the bus went quiet: a timeout
    frame = {};
    std::memcpy(&frame.can_id, data_, 4);
    frame.can_dlc = data_[4];  // any value: the driver must check it
    std::memcpy(frame.data, data_ + 8, 8);
    data_ += 16, size_ -= 16;
    return true;
  }

 private:
  const std::uint8_t*& data_;
  std::size_t& size_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  SimulatedClock clock;
  const LimbContext context{&clock, "", 10'000'000};
  LinkerHandL10 hand(Params(YAML::Load("{name: h, fault_check_every: 3, reconnect_initial_s: 0.001}"), "robot.limbs[0]"),
                     context, [&] { return std::make_unique<InputBus>(data, size); });
  std::array<double, linkerhand::kJoints> q{};
  const std::array<double, linkerhand::kJoints> target{0, 0.2, 0.4, 0.6, 0.8, 1, 0.1, 0.5, -3, 7};
  for (int attempt = 0; size >= 16 && attempt < 64; ++attempt) {
    clock.set(clock.now() + 1'000'000'000);  // past any reconnect backoff
    try {
      hand.connect();
      for (int i = 0; i < 8; ++i) {
        hand.read(q);
        for (double v : q) {
          if (!(v >= 0 && v <= 1)) __builtin_trap();
        }
        hand.command(target);
      }
    } catch (const LinkError&) {
    }
  }
  return 0;
}
