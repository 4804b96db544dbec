// The Realman driver against the fake controller: streaming, unit conversion, the
// controller's limits, every link fault ending in a LinkError, reconnect with backoff, and
// the protocol parser fed random bytes.
#include "drivers/realman_arm.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include "drivers/json_scan.h"
#include "fakes/fake_realman_controller.h"

namespace omni::robot {
namespace {

using fakes::FakeRealmanController;

constexpr Nanos kPeriod = 10'000'000;  // the driver's default period_s: 0.01

double degrees_to_radians(double degrees) { return degrees * std::numbers::pi / 180.0; }
std::int64_t radians_to_wire(double radians) { return std::llround(radians / std::numbers::pi * 180000.0); }

struct ArmFixture : ::testing::Test {
  SimulatedClock clock{1'000'000'000};
  LimbContext context{&clock, ""};

  std::unique_ptr<RealmanArm> make_arm(int port, const std::string& extra = "", const std::string& timeout = "0.2") {
    const YAML::Node node = YAML::Load("{name: right_arm, host: 127.0.0.1, port: " + std::to_string(port) +
                                       ", reply_timeout_s: " + timeout + extra + "}");
    return std::make_unique<RealmanArm>(Params(node, "robot.limbs[0]"), context);
  }
  void tick() { clock.set(clock.now() + kPeriod); }
};

TEST_F(ArmFixture, ReadsStateInRadians) {
  FakeRealmanController fake({.dof = 7, .joints = {10000, -20000, 30000, 0, 45000, -90000, 1}});
  auto arm = make_arm(fake.port());
  arm->connect();
  std::vector<double> q(7);
  arm->read(q);
  const double expected_degrees[7] = {10, -20, 30, 0, 45, -90, 0.001};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(q[i], degrees_to_radians(expected_degrees[i]), 1e-12) << i;
  EXPECT_GE(fake.state_requests(), 2u);  // one at connect, one for the read
}

TEST_F(ArmFixture, StreamsFramesInMillidegrees) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  std::vector<double> q(7, 0.0);
  for (int frame = 1; frame <= 100; ++frame) {
    tick();
    for (int j = 0; j < 7; ++j) q[j] = 0.001 * frame * (j + 1);  // at most 0.007 rad (0.4 deg) per frame
    arm->command(q);
  }
  // The fake applies every accepted frame: wait (bounded) until it has read all 100.
  for (int i = 0; i < 500 && fake.frames_accepted() < 100; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.frames_accepted(), 100u);
  EXPECT_EQ(fake.violations(), 0u);
  EXPECT_EQ(fake.malformed_requests(), 0u) << fake.last_malformed();
  const std::vector<std::int64_t> joints = fake.joints();
  for (int j = 0; j < 7; ++j) EXPECT_EQ(joints[j], radians_to_wire(0.1 * (j + 1))) << j;
  EXPECT_EQ(arm->stats().frames_clamped, 0u);
  EXPECT_EQ(arm->stats().stream_restarts, 1u);
  std::vector<double> measured(7);
  arm->read(measured);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(measured[j], 0.1 * (j + 1), 1e-5) << j;
}

TEST_F(ArmFixture, ClampsStepsToTheControllerLimits) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  std::vector<double> target(7, 0.0);
  target[2] = degrees_to_radians(30);  // far beyond 180 deg/s * 10 ms = 1.8 deg per frame
  tick();
  arm->command(target);
  for (int i = 0; i < 500 && fake.frames_accepted() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.joints()[2], 1800);
  EXPECT_EQ(arm->stats().frames_clamped, 1u);
  // Streaming on reaches the target at 1.8 deg per frame, the controller never objects.
  for (int frame = 0; frame < 20; ++frame) {
    tick();
    arm->command(target);
  }
  for (int i = 0; i < 500 && fake.frames_accepted() < 21; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.joints()[2], 30000);
  EXPECT_EQ(fake.violations(), 0u);
  // Commands closer together than the period are limited by the speed, not the period.
  tick();
  arm->command(std::vector<double>(7, 0.0));  // 30 deg back: clamped to 1.8 deg
  clock.set(clock.now() + kPeriod / 2);
  arm->command(std::vector<double>(7, 0.0));  // 5 ms later: 0.9 deg more
  for (int i = 0; i < 500 && fake.frames_accepted() < 23; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.joints()[2], 30000 - 1800 - 900);
}

TEST_F(ArmFixture, RejectsNonFiniteFramesWithoutSending) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  std::vector<double> q(7, 0.0);
  q[3] = std::nan("");
  tick();
  EXPECT_NO_THROW(arm->command(q));
  EXPECT_EQ(arm->stats().frames_rejected, 1u);
  EXPECT_EQ(arm->stats().frames_sent, 0u);
  std::vector<double> measured(7);
  arm->read(measured);  // the link is still fine
  EXPECT_EQ(fake.frames_accepted(), 0u);
}

TEST_F(ArmFixture, AfterAHoldTheNextFrameStartsFromTheMeasuredPosition) {
  FakeRealmanController fake({.dof = 7, .joints = {5000, 0, 0, 0, 0, 0, 0}});
  auto arm = make_arm(fake.port());
  arm->connect();
  tick();
  arm->command(std::vector<double>(7, 0.0));  // from 5 deg towards 0: limited to 1.8 deg
  arm->hold();
  for (int i = 0; i < 500 && fake.frames_accepted() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  fake.set_joints({5000, 0, 0, 0, 0, 0, 0});  // the arm was moved meanwhile (say by hand)
  std::vector<double> q(7);
  arm->read(q);
  tick();
  arm->command(std::vector<double>(7, 0.0));
  for (int i = 0; i < 500 && fake.frames_accepted() < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.joints()[0], 5000 - 1800);  // limited against the measured 5 deg, not the old frame
  EXPECT_EQ(arm->stats().stream_restarts, 2u);
}

TEST_F(ArmFixture, ControllerRejectionOfAFrameIsALinkError) {
  // A controller stricter than the driver (1 deg per frame) rejects the 1.8 deg frame.
  FakeRealmanController fake({.dof = 7, .max_step_wire = 1000});
  auto arm = make_arm(fake.port());
  arm->connect();
  tick();
  std::vector<double> q(7, degrees_to_radians(5));
  arm->command(q);
  for (int i = 0; i < 500 && fake.violations() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(fake.violations(), 1u);
  std::vector<double> measured(7);
  try {
    arm->read(measured);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("arm_err 16384"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("right_arm (realman 127.0.0.1:"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(arm->connected());
}

TEST_F(ArmFixture, LinkDropIsALinkErrorAndReconnectWorks) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  fake.drop_link();
  std::vector<double> q(7);
  // The drop lands within a poll cycle of the fake; a read either sees it or still succeeds.
  bool failed = false;
  for (int i = 0; i < 200 && !failed; ++i) {
    try {
      arm->read(q);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    } catch (const LinkError&) {
      failed = true;
    }
  }
  ASSERT_TRUE(failed);
  EXPECT_FALSE(arm->connected());
  EXPECT_THROW(arm->command(q), LinkError);  // nothing goes out on a closed link
  arm->connect();
  arm->read(q);
  EXPECT_EQ(fake.connections(), 2u);
}

TEST_F(ArmFixture, StalledControllerTimesOut) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port(), "", "0.05");
  arm->connect();
  fake.stall(true);
  std::vector<double> q(7);
  try {
    arm->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("no reply to get_current_arm_state within 50 ms"), std::string::npos) << e.what();
  }
  fake.stall(false);
  arm->connect();
  arm->read(q);
}

TEST_F(ArmFixture, GarbageRepliesAreALinkError) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  fake.garbage(true);
  std::vector<double> q(7);
  try {
    arm->read(q);
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("does not parse"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\\x07garbage\\xff"), std::string::npos) << e.what();
  }
  fake.garbage(false);
  arm->connect();
  arm->read(q);
}

TEST_F(ArmFixture, RepliesInTwoSegmentsAreReassembled) {
  FakeRealmanController fake({.dof = 7, .joints = {10000, -20000, 30000, 0, 45000, -90000, 1}});
  fake.split_replies(true);
  auto arm = make_arm(fake.port());
  arm->connect();
  std::vector<double> q(7);
  for (int frame = 1; frame <= 20; ++frame) {
    tick();
    arm->read(q);
    EXPECT_NEAR(q[1], degrees_to_radians(-20), 1e-12) << frame;
    arm->command(q);
  }
  EXPECT_EQ(fake.malformed_requests(), 0u) << fake.last_malformed();
  EXPECT_EQ(arm->stats().frames_sent, 20u);
}

TEST_F(ArmFixture, ControllerErrorCodeIsALinkError) {
  FakeRealmanController fake;
  auto arm = make_arm(fake.port());
  arm->connect();
  fake.set_arm_error(0x100D);  // collision
  std::vector<double> q(7);
  EXPECT_THROW(arm->read(q), LinkError);
  EXPECT_THROW(arm->connect(), LinkError);  // still reported at connect
  fake.set_arm_error(0);
  clock.set(clock.now() + kNanosPerSecond);  // past the backoff
  arm->connect();
  arm->read(q);
}

TEST_F(ArmFixture, ReconnectAttemptsBackOff) {
  FakeRealmanController fake;
  fake.refuse_connections(true);
  auto arm = make_arm(fake.port());
  auto refused_at_least = [&](std::uint64_t n) {
    for (int i = 0; i < 500 && fake.refused() < n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return fake.refused();
  };
  EXPECT_THROW(arm->connect(), LinkError);
  EXPECT_EQ(refused_at_least(1), 1u);
  try {
    arm->connect();  // within the 100 ms backoff: not even tried
    FAIL() << "expected a LinkError";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("backoff"), std::string::npos) << e.what();
  }
  clock.set(clock.now() + 100'000'000);
  EXPECT_THROW(arm->connect(), LinkError);  // second attempt; the backoff doubles to 200 ms
  EXPECT_EQ(refused_at_least(2), 2u);
  clock.set(clock.now() + 100'000'000);
  EXPECT_THROW(arm->connect(), LinkError);  // 100 of 200 ms: not tried
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(fake.refused(), 2u);
  EXPECT_EQ(arm->connection_failures(), 2);
  fake.refuse_connections(false);
  clock.set(clock.now() + 100'000'000);
  arm->connect();
  EXPECT_EQ(arm->connection_failures(), 0);
  std::vector<double> q(7);
  arm->read(q);
}

TEST_F(ArmFixture, NothingListeningIsALinkError) {
  int port;
  {
    FakeRealmanController fake;
    port = fake.port();
  }
  auto arm = make_arm(port);
  EXPECT_THROW(arm->connect(), LinkError);
}

TEST_F(ArmFixture, RealtimePushServesReads) {
  FakeRealmanController fake({.dof = 7, .joints = {1000, 2000, 3000, 4000, 5000, 6000, 7000}});
  auto arm = make_arm(fake.port(), ", realtime_push: {enabled: true, port: 0, cycle_ms: 5}");
  arm->connect();
  EXPECT_TRUE(fake.pushing());
  std::vector<double> q(7);
  for (int i = 0; i < 500 && arm->stats().pushed_states == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    arm->read(q);
  }
  ASSERT_GT(arm->stats().pushed_states, 0u);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(q[j], degrees_to_radians(j + 1), 1e-12) << j;
}

TEST_F(ArmFixture, PushesFromAnotherAddressAreIgnored) {
  FakeRealmanController fake({.dof = 7, .joints = {1000, 2000, 3000, 4000, 5000, 6000, 7000}});
  auto arm = make_arm(fake.port(), ", realtime_push: {enabled: true, port: 0, cycle_ms: 5}");
  arm->connect();
  // Another host on the network (127.0.0.2: loopback, not the controller's 127.0.0.1)
  // pushing a state of its own to the driver's port.
  const int other = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(other, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  from.sin_addr.s_addr = htonl(0x7f000002);
  ASSERT_EQ(::bind(other, reinterpret_cast<sockaddr*>(&from), sizeof from), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(arm->push_port()));
  to.sin_addr.s_addr = htonl(0x7f000001);
  const std::string forged = R"({"joint_status":{"joint_position":[90000,0,0,0,0,0,0]},"arm_err":0,"sys_err":0})";
  std::vector<double> q(7);
  for (int i = 0; i < 500 && arm->stats().foreign_datagrams == 0; ++i) {
    ::sendto(other, forged.data(), forged.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    arm->read(q);
  }
  ::close(other);
  EXPECT_GT(arm->stats().foreign_datagrams, 0u);
  EXPECT_NEAR(q[0], degrees_to_radians(1), 1e-12) << "the forged state was taken";
}

TEST_F(ArmFixture, ConfigErrorsNameTheKey) {
  const auto make = [&](const std::string& yaml) {
    return RealmanArm(Params(YAML::Load(yaml), "robot.limbs[0]"), context);
  };
  EXPECT_THROW(make("{name: a, dof: 9}"), ConfigError);
  EXPECT_THROW(make("{name: a, max_step_deg: 12}"), ConfigError);
  EXPECT_THROW(make("{name: a, period_s: 0}"), ConfigError);
  EXPECT_THROW(make("{name: a, realtime_push: {enabled: true, cycle_ms: 7}}"), ConfigError);
  try {
    make("{name: a, realtime_push: {enable: true}}");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.limbs[0].realtime_push"), std::string::npos) << e.what();
  }
}

TEST(RealmanProtocol, FormatsMovejCanfd) {
  std::array<char, 256> buffer;
  const std::int64_t joints[] = {1000, -20000, 0};
  EXPECT_EQ(realman::format_movej_canfd(joints, true, buffer),
            "{\"command\":\"movej_canfd\",\"joint\":[1000,-20000,0],\"follow\":true,\"expand\":0}\r\n");
  EXPECT_EQ(realman::to_wire(std::numbers::pi / 2), 90000);
  EXPECT_EQ(realman::to_wire(-degrees_to_radians(0.0015)), -2);  // rounds to nearest
}

TEST(RealmanProtocol, ParsesTheDocumentedReplies) {
  const realman::Reply state = realman::parse_reply(
      R"({"state":"current_arm_state","arm_state":{"joint":[1,-2,3,4,5,6,7],"pose":[0,0,0,0,0,0],"arm_err":0,"sys_err":0}})", "t");
  EXPECT_EQ(state.kind, realman::ReplyKind::arm_state);
  ASSERT_EQ(state.joints, 7u);
  EXPECT_EQ(state.joint[1], -2);
  const realman::Reply push =
      realman::parse_reply(R"({"joint_status":{"joint_position":[10,20]},"arm_err":3,"sys_err":0})", "t");
  EXPECT_EQ(push.kind, realman::ReplyKind::pushed_state);
  EXPECT_EQ(push.joints, 2u);
  EXPECT_EQ(push.arm_err, 3);
  const realman::Reply ack = realman::parse_reply(R"({"command":"set_realtime_push","state":true})", "t");
  EXPECT_EQ(ack.kind, realman::ReplyKind::command);
  EXPECT_EQ(ack.name, "set_realtime_push");
  EXPECT_EQ(ack.ok, true);
  EXPECT_THROW(realman::parse_reply(R"({"state":"current_arm_state","arm_state":{"joint":[1.5]}})", "t"), LinkError);
  EXPECT_THROW(realman::parse_reply(R"({"state":"current_arm_state"})", "t"), LinkError);
  // A state report without its error codes is broken, not "no error".
  EXPECT_THROW(realman::parse_reply(R"({"state":"current_arm_state","arm_state":{"joint":[1],"arm_err":0}})", "t"),
               LinkError);
  EXPECT_THROW(realman::parse_reply(R"({"joint_status":{"joint_position":[10]},"arm_err":0})", "t"), LinkError);
  // Joint values past a full turn are refused before any arithmetic (the step clamp would
  // overflow on INT64_MAX).
  EXPECT_THROW(realman::parse_reply(
                   R"({"state":"current_arm_state","arm_state":{"joint":[9223372036854775807],"arm_err":0,"sys_err":0}})", "t"),
               LinkError);
  EXPECT_THROW(realman::parse_reply(R"({"joint_status":{"joint_position":[360001]},"arm_err":0,"sys_err":0})", "t"),
               LinkError);
  EXPECT_THROW(realman::parse_reply(R"([1,2])", "t"), LinkError);
  EXPECT_THROW(realman::parse_reply(R"({"a":1}})", "t"), LinkError);
  EXPECT_THROW(realman::parse_reply("", "t"), LinkError);
}

TEST(RealmanProtocol, RandomBytesNeverCrashTheParser) {
  std::mt19937 random(7);
  const std::string valid =
      R"({"state":"current_arm_state","arm_state":{"joint":[1000,-2000,3000,0,0,0,0],"pose":[0,0,0,0,0,0],"arm_err":0,"sys_err":0}})";
  const std::string alphabet = "{}[]\":,-0123456789.eE+ \\truefalsnl\x01\xff";
  int parsed = 0, rejected = 0;
  for (int round = 0; round < 6000; ++round) {
    std::string message;
    if (round % 3 == 0) {  // random bytes
      message.resize(random() % 200);
      for (char& c : message) c = static_cast<char>(random());
    } else if (round % 3 == 1) {  // random JSON-ish tokens
      message.resize(random() % 120);
      for (char& c : message) c = alphabet[random() % alphabet.size()];
    } else {  // a valid reply with a few bytes changed, cut, or a deep nest
      message = valid;
      for (int k = 0; k < 1 + static_cast<int>(random() % 3); ++k) message[random() % message.size()] = static_cast<char>(random());
      if (random() % 4 == 0) message.resize(random() % message.size());
      if (random() % 16 == 0) message = std::string(1000, '[') + std::string(1000, ']');
    }
    try {
      realman::parse_reply(message, "fuzz");
      ++parsed;
    } catch (const LinkError&) {
      ++rejected;
    }
  }
  EXPECT_EQ(parsed + rejected, 6000);
  EXPECT_GT(rejected, 3000);
}

TEST(JsonScan, StrictGrammar) {
  EXPECT_TRUE(json::valid(R"( {"a":[1,-2,{"b":"x\n\u00e9"}],"c":true,"d":null,"e":-0.5e+3} )"));
  EXPECT_FALSE(json::valid(R"({"a":01})"));   // leading zero
  EXPECT_FALSE(json::valid("[1,]"));
  EXPECT_FALSE(json::valid(R"("\x")"));       // bad escape
  EXPECT_FALSE(json::valid("\"tab\there\""));  // raw control character
  EXPECT_FALSE(json::valid("{} {}"));
  EXPECT_FALSE(json::valid("tru"));
  EXPECT_FALSE(json::valid(""));
  std::string deep = std::string(json::kMaxDepth + 1, '[') + std::string(json::kMaxDepth + 1, ']');
  EXPECT_TRUE(json::valid(deep));
  deep = "[" + deep + "]";
  EXPECT_FALSE(json::valid(deep));
  EXPECT_EQ(json::integer("9223372036854775807"), INT64_MAX);
  EXPECT_EQ(json::integer("-9223372036854775808"), INT64_MIN);
  EXPECT_EQ(json::integer("9223372036854775808"), std::nullopt);
  EXPECT_EQ(json::integer("1.0"), std::nullopt);
  EXPECT_EQ(json::integer("1e3"), std::nullopt);
  const std::string object = R"({"x":{"y":[1,2]},"y":"s","z":false})";
  EXPECT_EQ(json::member(object, "y"), R"("s")");  // the top-level member, not the nested one
  EXPECT_EQ(json::member(object, "w"), std::nullopt);
  EXPECT_EQ(json::string(*json::member(object, "y")), "s");
  EXPECT_EQ(json::boolean(*json::member(object, "z")), false);
  std::array<std::int64_t, 2> two;
  EXPECT_EQ(json::integers(*json::member(*json::member(object, "x"), "y"), two), 2u);
  std::array<std::int64_t, 1> one;
  EXPECT_EQ(json::integers("[1,2]", one), std::nullopt);  // does not fit: refused, not cut
  EXPECT_EQ(json::integers("[1,\"2\"]", two), std::nullopt);
}

TEST(RealmanProtocol, LineBufferSplitsAndReportsJams) {
  realman::LineBuffer lines;
  const std::string stream = "{\"a\":1}\r\n\r\n{\"b\":2}\n{\"c\"";
  auto space = lines.space();
  std::copy(stream.begin(), stream.end(), space.begin());
  lines.commit(stream.size());
  EXPECT_EQ(lines.next_line(), "{\"a\":1}");
  EXPECT_EQ(lines.next_line(), "");
  EXPECT_EQ(lines.next_line(), "{\"b\":2}");
  EXPECT_EQ(lines.next_line(), std::nullopt);
  EXPECT_FALSE(lines.jammed());
  // Random bytes: bounded work, and a buffer without newlines is reported as jammed.
  std::mt19937 random(3);
  lines.clear();
  for (int chunk = 0; chunk < 2000 && !lines.jammed(); ++chunk) {
    auto room = lines.space();
    const std::size_t n = std::min<std::size_t>(room.size(), 64);
    for (std::size_t i = 0; i < n; ++i) room[i] = static_cast<std::uint8_t>('a' + random() % 26);
    lines.commit(n);
    while (lines.next_line()) {
    }
  }
  EXPECT_TRUE(lines.jammed());
}

}  // namespace
}  // namespace omni::robot
