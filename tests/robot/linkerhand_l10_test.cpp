// The LinkerHand L10 driver against the fake CAN bus (socketpair of can_frame records):
// positions both ways, fault codes, CAN error frames, silence, link loss and reconnect,
// and the frame handling fed random frames.
#include "drivers/linkerhand_l10.h"

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <yaml-cpp/yaml.h>

#include <random>

#include "fakes/fake_can_bus.h"

namespace omni::robot {
namespace {

using fakes::FakeCanBus;
using linkerhand::FdCanTransport;

struct L10Fixture : ::testing::Test {
  SimulatedClock clock{1'000'000'000};
  LimbContext context{&clock, ""};
  FakeCanBus fake{0x28};

  std::unique_ptr<LinkerHandL10> make_hand(const std::string& extra = "") {
    return std::make_unique<LinkerHandL10>(
        Params(YAML::Load("{name: left_hand, side: left, reply_timeout_s: 0.2" + extra + "}"), "robot.limbs[2]"), context,
        [this] { return std::make_unique<FdCanTransport>(fake.open_endpoint(), "left_hand (fake can)"); });
  }
  void past_backoff() { clock.set(clock.now() + 10 * kNanosPerSecond); }
};

TEST_F(L10Fixture, ReadsNormalizedPositions) {
  fake.set_positions({255, 0, 51, 102, 153, 204, 255, 0, 85, 170});
  auto hand = make_hand();
  hand->connect();
  EXPECT_EQ(hand->can_id(), 0x28u);
  std::vector<double> q(10);
  hand->read(q);
  const double expected[10] = {0.0, 1.0, 0.8, 0.6, 0.4, 0.2, 0.0, 1.0, 2.0 / 3.0, 1.0 / 3.0};
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(q[i], expected[i], 1e-12) << i;
}

TEST_F(L10Fixture, CommandsSendRawPositionsInTwoFrames) {
  auto hand = make_hand();
  hand->connect();
  hand->command(std::vector<double>{0.0, 1.0, 0.5, 0.2, 0.8, 1.2, -1.0, 0.1, 0.6, 0.3});
  std::vector<double> q(10);
  hand->read(q);  // the read's request queues behind the commands: they have landed
  EXPECT_EQ(fake.positions(), (std::array<std::uint8_t, 10>{255, 0, 128, 204, 51, 0, 255, 230, 102, 179}));
  EXPECT_EQ(fake.position_commands(), 2u);
  EXPECT_NEAR(q[2], 1.0 - 128 / 255.0, 1e-12);
  EXPECT_EQ(fake.foreign_frames(), 0u);
}

TEST_F(L10Fixture, ReadsWithPositionQueriesToo) {
  fake.set_positions({1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  auto hand = make_hand(", state_request: positions");
  hand->connect();
  std::vector<double> q(10);
  hand->read(q);
  EXPECT_NEAR(q[9], 1.0 - 10 / 255.0, 1e-12);
  EXPECT_EQ(fake.state_requests(), 0u);     // no 0x09
  EXPECT_EQ(fake.position_commands(), 0u);  // empty frames query, they do not move the hand
}

TEST_F(L10Fixture, HoldSendsTheMeasuredPositions) {
  fake.set_positions({10, 20, 30, 40, 50, 60, 70, 80, 90, 100});
  auto hand = make_hand();
  hand->connect();
  fake.set_positions({0, 0, 0, 0, 0, 0, 0, 0, 0, 0});  // moved since the last read
  hand->hold();
  std::vector<double> q(10);
  hand->read(q);
  EXPECT_EQ(fake.positions(), (std::array<std::uint8_t, 10>{10, 20, 30, 40, 50, 60, 70, 80, 90, 100}));
}

TEST_F(L10Fixture, MotorFaultIsALinkError) {
  auto hand = make_hand(", fault_check_every: 1");
  hand->connect();
  fake.set_faults({0, 0, 4, 0, 0}, {0, 0, 0, 0, 0});
  std::vector<double> q(10);
  try {
    hand->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("motor fault: frame 0x35 byte 2 = 0x04"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hand->connect(), LinkError);  // connect checks the faults too
  fake.set_faults({}, {});
  past_backoff();
  hand->connect();
  hand->read(q);
}

TEST_F(L10Fixture, FaultsAreCheckedEveryNthRead) {
  auto hand = make_hand(", fault_check_every: 3");
  hand->connect();
  std::vector<double> q(10);
  for (int i = 0; i < 9; ++i) hand->read(q);
  EXPECT_EQ(hand->stats().fault_checks, 1u + 3u);  // connect + reads 3, 6, 9
}

TEST_F(L10Fixture, CanErrorFrameIsALinkError) {
  auto hand = make_hand();
  hand->connect();
  fake.send_error_frame(CAN_ERR_BUSOFF);
  std::vector<double> q(10);
  try {
    hand->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("CAN error frame (class 0x40, bus off)"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(hand->connected());
  hand->connect();
  hand->read(q);
}

TEST_F(L10Fixture, SilentHandTimesOut) {
  auto hand = make_hand();
  hand->connect();
  fake.silent(true);
  std::vector<double> q(10);
  try {
    hand->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("no state reply within 200 ms"), std::string::npos) << e.what();
  }
  fake.silent(false);
  hand->connect();
  hand->read(q);
}

TEST_F(L10Fixture, LinkLossIsALinkErrorAndReconnectWorks) {
  auto hand = make_hand();
  hand->connect();
  fake.drop_link();
  std::vector<double> q(10);
  EXPECT_THROW(hand->read(q), LinkError);
  EXPECT_THROW(hand->command(q), LinkError);  // closed: nothing is sent
  hand->connect();
  hand->read(q);
  EXPECT_EQ(hand->stats().connects, 2u);
}

TEST_F(L10Fixture, MissingInterfaceBacksOff) {
  fake.interface_down(true);
  auto hand = make_hand();
  EXPECT_THROW(hand->connect(), LinkError);
  try {
    hand->connect();
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("backoff"), std::string::npos) << e.what();
  }
  fake.interface_down(false);
  past_backoff();
  hand->connect();
}

TEST_F(L10Fixture, SocketCanOnAMissingInterfaceNamesIt) {
  LinkerHandL10 hand(Params(YAML::Load("{name: h, interface: nocan7}"), "robot.limbs[2]"), context);
  try {
    hand.connect();
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("nocan7"), std::string::npos) << e.what();
  }
}

TEST_F(L10Fixture, SocketCanOnVcanWhenPresent) {
  if (if_nametoindex("vcan0") == 0) GTEST_SKIP() << "no vcan0 (modprobe vcan; ip link add vcan0 type vcan; ip link set vcan0 up)";
  // Nothing answers on a bare vcan: the connect times out after opening the socket.
  LinkerHandL10 hand(Params(YAML::Load("{name: h, interface: vcan0, reply_timeout_s: 0.02}"), "robot.limbs[2]"), context);
  try {
    hand.connect();
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("no state reply"), std::string::npos) << e.what();
  }
}

TEST_F(L10Fixture, ConfigChoosesTheId) {
  const auto make = [&](const std::string& yaml) { return LinkerHandL10(Params(YAML::Load(yaml), "robot.limbs[2]"), context); };
  EXPECT_EQ(make("{name: h}").can_id(), 0x27u);
  EXPECT_EQ(make("{name: h, side: left}").can_id(), 0x28u);
  EXPECT_EQ(make("{name: h, can_id: 0x30}").can_id(), 0x30u);
  EXPECT_THROW(make("{name: h, can_id: 0x1234}"), ConfigError);
  EXPECT_THROW(make("{name: h, side: middle}"), ConfigError);
}

// A bus that answers with random frames: every read either succeeds or is a LinkError.
class RandomBus final : public linkerhand::CanTransport {
 public:
  explicit RandomBus(std::mt19937& random) : random_(random) {}
  void send(const can_frame&) override {}
  bool receive(can_frame& frame, const link::Deadline&) override {
    if (random_() % 64 == 0) return false;  // silence now and then
    frame = can_frame{};
    const unsigned r = random_() % 16;
    frame.can_id = r == 0 ? (CAN_ERR_FLAG | (random_() & CAN_ERR_MASK)) : r == 1 ? (random_() & CAN_EFF_MASK) | CAN_EFF_FLAG : (r < 8 ? 0x27u : random_() & CAN_SFF_MASK);
    frame.can_dlc = static_cast<std::uint8_t>(random_() % 16);  // beyond 8 too: the driver must not trust it
    const std::uint8_t functions[] = {0x01, 0x04, 0x35, 0x36, 0x09, 0x20, 0xFF};
    frame.data[0] = functions[random_() % 7];
    for (int i = 1; i < 8; ++i) frame.data[i] = random_() % 4 == 0 ? static_cast<std::uint8_t>(random_()) : 0;
    return true;
  }

 private:
  std::mt19937& random_;
};

TEST_F(L10Fixture, RandomFramesNeverCrashTheDriver) {
  std::mt19937 random(21);
  LinkerHandL10 hand(Params(YAML::Load("{name: h, fault_check_every: 2, reconnect_initial_s: 0.001}"), "robot.limbs[2]"),
                     context, [&] { return std::make_unique<RandomBus>(random); });
  std::vector<double> q(10);
  int reads = 0, errors = 0;
  for (int round = 0; round < 3000; ++round) {
    try {
      if (!hand.connected()) {
        clock.set(clock.now() + kNanosPerSecond);
        hand.connect();
      }
      hand.read(q);
      ++reads;
      for (double v : q) ASSERT_TRUE(v >= 0.0 && v <= 1.0);
    } catch (const LinkError&) {
      ++errors;
    }
  }
  EXPECT_EQ(reads + errors, 3000);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace omni::robot
