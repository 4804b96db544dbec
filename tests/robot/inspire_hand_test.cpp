// The Inspire driver against the fake hand on a pty: frames byte for byte, unit
// conversion, split/noisy/corrupted/missing replies, reconnect, and the frame decoder fed
// random bytes.
#include "drivers/inspire_hand.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <random>

#include "fakes/fake_inspire_hand.h"

namespace omni::robot {
namespace {

using fakes::FakeInspireHand;

struct HandFixture : ::testing::Test {
  SimulatedClock clock{1'000'000'000};
  LimbContext context{&clock, ""};
  FakeInspireHand fake;

  std::unique_ptr<InspireHand> make_hand(const std::string& extra = "") {
    return std::make_unique<InspireHand>(
        Params(YAML::Load("{name: right_hand, device: " + fake.slave_path() + ", reply_timeout_s: 0.2" + extra + "}"),
               "robot.limbs[1]"),
        context);
  }
  void past_backoff() { clock.set(clock.now() + 10 * kNanosPerSecond); }
};

TEST(InspireProtocol, EncodesTheManualsFrames) {
  std::array<std::uint8_t, inspire::kMaxFrame> frame;
  // Read 12 bytes of ANGLE_ACT (1546 = 0x060A) from hand 1; checksum 0x01+0x04+0x11+0x0A+0x06+0x0C = 0x32.
  const std::size_t n = inspire::encode_read(1, inspire::kAngleAct, 12, frame);
  EXPECT_EQ(std::vector<std::uint8_t>(frame.begin(), frame.begin() + n),
            (std::vector<std::uint8_t>{0xEB, 0x90, 0x01, 0x04, 0x11, 0x0A, 0x06, 0x0C, 0x32}));
  // Write ANGLE_SET (1486 = 0x05CE) = 1000 (0x03E8) x 6 to hand 1: len 15.
  std::array<std::uint8_t, 12> data;
  for (int i = 0; i < 6; ++i) {
    data[2 * i] = 0xE8;
    data[2 * i + 1] = 0x03;
  }
  const std::size_t m = inspire::encode_write(1, inspire::kAngleSet, data, frame);
  ASSERT_EQ(m, 20u);
  unsigned sum = 0x01 + 0x0F + 0x12 + 0xCE + 0x05 + 6 * (0xE8 + 0x03);
  EXPECT_EQ(frame[3], 0x0F);
  EXPECT_EQ(frame[4], 0x12);
  EXPECT_EQ(frame[5], 0xCE);
  EXPECT_EQ(frame[6], 0x05);
  EXPECT_EQ(frame[19], sum & 0xFF);
}

TEST_F(HandFixture, ReadsNormalizedValues) {
  fake.set_registers(inspire::kAngleAct, {1000, 0, 500, 250, 750, 100});
  auto hand = make_hand();
  hand->connect();
  std::vector<double> q(6);
  hand->read(q);
  const double expected[6] = {0.0, 1.0, 0.5, 0.75, 0.25, 0.9};
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(q[i], expected[i]) << i;
}

TEST_F(HandFixture, CommandsWriteAngleSetInRawUnits) {
  auto hand = make_hand();
  hand->connect();
  hand->command(std::vector<double>{0.0, 1.0, 0.5, 0.25, 0.999, 0.0004});
  EXPECT_EQ(fake.registers(inspire::kAngleSet), (std::array<std::uint16_t, 6>{1000, 0, 500, 750, 1, 1000}));
  hand->command(std::vector<double>{1.5, -0.2, 0, 0, 0, 0});  // outside 0..1: clamped at the wire
  EXPECT_EQ(fake.registers(inspire::kAngleSet), (std::array<std::uint16_t, 6>{0, 1000, 1000, 1000, 1000, 1000}));
  std::vector<double> q(6);
  hand->read(q);  // the fake moved there
  EXPECT_DOUBLE_EQ(q[0], 1.0);
  EXPECT_EQ(fake.angle_writes(), 2u);
  EXPECT_EQ(fake.bad_requests(), 0u);
}

TEST_F(HandFixture, NonFiniteCommandIsNotSent) {
  auto hand = make_hand();
  hand->connect();
  hand->command(std::vector<double>{0, 0, std::nan(""), 0, 0, 0});
  EXPECT_EQ(fake.angle_writes(), 0u);
  EXPECT_EQ(hand->stats().frames_rejected, 1u);
}

TEST_F(HandFixture, WritesConfiguredSpeedAndForceAtConnect) {
  auto hand = make_hand(", speed: 300, force: 200");
  hand->connect();
  EXPECT_EQ(fake.registers(inspire::kSpeedSet), (std::array<std::uint16_t, 6>{300, 300, 300, 300, 300, 300}));
  EXPECT_EQ(fake.registers(inspire::kForceSet), (std::array<std::uint16_t, 6>{200, 200, 200, 200, 200, 200}));
}

TEST_F(HandFixture, HoldKeepsTheMeasuredPosition) {
  fake.set_registers(inspire::kAngleAct, {900, 800, 700, 600, 500, 400});
  auto hand = make_hand();
  hand->connect();
  std::vector<double> q(6);
  hand->read(q);
  hand->hold();
  EXPECT_EQ(fake.registers(inspire::kAngleSet), (std::array<std::uint16_t, 6>{900, 800, 700, 600, 500, 400}));
}

TEST_F(HandFixture, SplitAndNoisyRepliesStillParse) {
  fake.set_registers(inspire::kAngleAct, {10, 20, 30, 40, 50, 60});
  auto hand = make_hand();
  hand->connect();
  fake.split_replies(true);
  fake.noise(true);
  std::vector<double> q(6);
  for (int i = 0; i < 10; ++i) hand->read(q);
  EXPECT_DOUBLE_EQ(q[5], 1.0 - 60 / 1000.0);
  hand->command(std::vector<double>(6, 0.5));
  EXPECT_EQ(fake.registers(inspire::kAngleSet)[0], 500);
}

TEST_F(HandFixture, CorruptedReplyIsALinkErrorThenReconnects) {
  auto hand = make_hand();
  hand->connect();
  fake.corrupt_replies(1);
  std::vector<double> q(6);
  try {
    hand->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("right_hand (inspire /dev/pts/"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("wrong checksum"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(hand->connected());
  hand->connect();  // reopens the serial port
  hand->read(q);
  EXPECT_EQ(hand->stats().connects, 2u);
}

TEST_F(HandFixture, SilentHandTimesOut) {
  auto hand = make_hand();
  hand->connect();
  fake.silent(true);
  std::vector<double> q(6);
  try {
    hand->command(std::vector<double>(6, 0.1));
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("no reply to write ANGLE_SET within 200 ms"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hand->connect(), LinkError);  // still silent: the connect's first read fails
  fake.silent(false);
  past_backoff();
  hand->connect();
  hand->read(q);
}

TEST_F(HandFixture, AnotherHandIdIsNotAnswered) {
  auto hand = make_hand(", hand_id: 2");
  EXPECT_THROW(hand->connect(), LinkError);
  EXPECT_GT(fake.requests(), 0u);
}

TEST_F(HandFixture, OutOfRangeAnglesAreALinkError) {
  auto hand = make_hand();
  hand->connect();
  fake.set_registers(inspire::kAngleAct, {0, 0, 0, 0, 0, 0xFFFF});
  std::vector<double> q(6);
  EXPECT_THROW(hand->read(q), LinkError);
}

TEST_F(HandFixture, MissingDeviceIsALinkError) {
  InspireHand hand(Params(YAML::Load("{name: h, device: /nonexistent/tty}"), "robot.limbs[1]"), context);
  try {
    hand.connect();
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("open /nonexistent/tty"), std::string::npos) << e.what();
  }
}

TEST_F(HandFixture, ConfigErrorsNameTheKey) {
  const auto make = [&](const std::string& yaml) { return InspireHand(Params(YAML::Load(yaml), "robot.limbs[1]"), context); };
  EXPECT_THROW(make("{name: h, baud: 12345}"), ConfigError);
  EXPECT_THROW(make("{name: h, hand_id: 0}"), ConfigError);
  EXPECT_THROW(make("{name: h, speed: 1001}"), ConfigError);
}

TEST(InspireProtocol, DecoderResyncsOnNoiseAndSplits) {
  std::mt19937 random(11);
  inspire::FrameDecoder decoder(inspire::kReplyHeader0, inspire::kReplyHeader1);
  std::vector<std::uint8_t> stream;
  int sent = 0;
  for (int k = 0; k < 300; ++k) {
    for (int j = 0; j < static_cast<int>(random() % 5); ++j) stream.push_back(static_cast<std::uint8_t>(random() % 0x80));  // noise without 0x90
    std::array<std::uint8_t, 12> data;
    for (auto& b : data) b = static_cast<std::uint8_t>(random());
    std::array<std::uint8_t, inspire::kMaxFrame> frame;
    const std::size_t n = inspire::encode(inspire::kReplyHeader0, inspire::kReplyHeader1, 1, inspire::kRead,
                                          inspire::kAngleAct, std::span(data).first(random() % 13), frame);
    stream.insert(stream.end(), frame.begin(), frame.begin() + n);
    ++sent;
  }
  int received = 0;
  inspire::Frame frame;
  for (std::size_t at = 0; at < stream.size();) {
    const std::size_t piece = std::min<std::size_t>(1 + random() % 7, stream.size() - at);
    decoder.push(std::span(stream).subspan(at, piece));
    at += piece;
    inspire::FrameDecoder::Result result;
    while ((result = decoder.next(frame)) != inspire::FrameDecoder::Result::need_more) {
      ASSERT_EQ(result, inspire::FrameDecoder::Result::frame);
      EXPECT_EQ(frame.address, inspire::kAngleAct);
      ++received;
    }
  }
  EXPECT_EQ(received, sent);
}

TEST(InspireProtocol, RandomBytesNeverCrashTheDecoder) {
  std::mt19937 random(5);
  inspire::FrameDecoder decoder(inspire::kReplyHeader0, inspire::kReplyHeader1);
  inspire::Frame frame;
  std::uint64_t frames = 0, bad = 0;
  for (int buffer = 0; buffer < 5000; ++buffer) {
    std::vector<std::uint8_t> bytes(random() % 100);
    for (auto& b : bytes) {
      const unsigned r = random() % 8;
      b = r == 0 ? 0x90 : r == 1 ? 0xEB : static_cast<std::uint8_t>(random());  // headers are common
    }
    decoder.push(bytes);
    for (int step = 0; step < 1000; ++step) {  // bounded: each call consumes or waits
      const auto result = decoder.next(frame);
      if (result == inspire::FrameDecoder::Result::need_more) break;
      (result == inspire::FrameDecoder::Result::frame ? frames : bad)++;
      ASSERT_LE(frame.size, inspire::kMaxData);
    }
  }
  EXPECT_GT(decoder.skipped_bytes(), 0u);
  EXPECT_GT(bad + frames, 0u);
}

}  // namespace
}  // namespace omni::robot
