// core/params: typed reads whose errors name the full key path, reject_unknown for typos,
// and apply_override for --set.
#include <gtest/gtest.h>

#include <string>

#include "core/params.h"

namespace omni::robot {
namespace {

Params parse(const std::string& yaml) { return Params(YAML::Load(yaml), ""); }

// The message of the ConfigError `f` throws ("" if none).
template <typename F>
std::string config_error(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, ReadsTypedValuesAndDefaults) {
  const Params root = parse("rates: {policy_hz: 15, command_hz: 100.5}\nname: sim\nlist: [1, 2.5]\non: true");
  const Params rates = root.child("rates");
  EXPECT_EQ(rates.integer("policy_hz"), 15);
  EXPECT_DOUBLE_EQ(rates.number("command_hz"), 100.5);
  EXPECT_DOUBLE_EQ(rates.number("camera_hz", 30), 30);
  EXPECT_EQ(root.string("name"), "sim");
  EXPECT_EQ(root.numbers("list"), (std::vector<double>{1, 2.5}));
  EXPECT_TRUE(root.flag("on", false));
  EXPECT_EQ(root.strings("missing", {"a"}), (std::vector<std::string>{"a"}));
  EXPECT_EQ(rates.key_path("policy_hz"), "rates.policy_hz");
}

TEST(Params, ErrorsNameTheKeyPath) {
  const Params root = parse("robot: {limbs: [{driver: sim_arm, port: x}]}\nrates: {policy_hz: [1]}");
  const std::vector<Params> limbs = root.child("robot").list("limbs");
  ASSERT_EQ(limbs.size(), 1u);
  EXPECT_EQ(config_error([&] { limbs[0].integer("port"); }), "robot.limbs[0].port: expected an integer, got 'x'");
  EXPECT_EQ(config_error([&] { limbs[0].string("name"); }), "robot.limbs[0].name: missing (expected a string)");
  EXPECT_EQ(config_error([&] { root.child("rates").number("policy_hz"); }),
            "rates.policy_hz: expected a number, got a list");
  EXPECT_EQ(config_error([&] { root.child("rates").choice("clock", {"realtime", "simulated"}, "wall"); }),
            "rates.clock: 'wall' is not one of: realtime, simulated");
  EXPECT_EQ(config_error([&] { parse("robot: 3").child("robot"); }), "robot: expected a mapping, got '3'");
  EXPECT_EQ(config_error([&] { parse("a: [1, x]").numbers("a"); }), "a: element 1 is not a number: 'x'");
}

TEST(Params, RejectUnknownNamesEveryUnreadKey) {
  const Params root = parse("rates: {policy_hz: 30, comand_hz: 100, camera_hz: 30, extra: 1}");
  const Params rates = root.child("rates");
  rates.number("policy_hz", 30);
  rates.number("camera_hz", 30);
  rates.number("command_hz", 100);  // absent: read with its default
  EXPECT_EQ(config_error([&] { rates.reject_unknown(); }), "unknown config key(s): rates.comand_hz, rates.extra");
  // Copies share what was read.
  const Params copy = rates;
  copy.number("comand_hz");
  copy.number("extra");
  EXPECT_NO_THROW(rates.reject_unknown());
}

TEST(Params, ApplyOverrideSetsAndCreatesKeys) {
  YAML::Node root = YAML::Load("rates: {policy_hz: 30}\npolicy: {task: pick}");
  apply_override(root, "rates.policy_hz=15");
  apply_override(root, "policy.task=pour");
  apply_override(root, "loop.clock=simulated");           // a new section
  apply_override(root, "robot.limits.lower=[-1, -2]");     // a list, two levels created
  const Params p(root, "");
  EXPECT_EQ(p.child("rates").integer("policy_hz"), 15);
  EXPECT_EQ(p.child("policy").string("task"), "pour");
  EXPECT_EQ(p.child("loop").string("clock"), "simulated");
  EXPECT_EQ(p.child("robot").child("limits").numbers("lower"), (std::vector<double>{-1, -2}));
}

TEST(Params, ApplyOverrideRejectsBadAssignments) {
  YAML::Node root = YAML::Load("rates: {policy_hz: 30}");
  EXPECT_NE(config_error([&] { apply_override(root, "rates.policy_hz"); }).find("expected key.path=value"),
            std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "=3"); }).find("expected key.path=value"), std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "rates..x=3"); }).find("empty key"), std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "rates.policy_hz.x=3"); }).find("not a mapping"), std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "rates.policy_hz=[1,"); }).find("does not parse"), std::string::npos);
  // Nothing of the failed overrides stuck.
  EXPECT_EQ(Params(root, "").child("rates").integer("policy_hz"), 30);
}

TEST(Params, ApplyOverrideReachesIntoLists) {
  YAML::Node root = YAML::Load("robot: {limbs: [{driver: realman, port: 8080}, {driver: inspire, device: /dev/ttyUSB0}]}");
  apply_override(root, "robot.limbs[0].port=18080");
  apply_override(root, "robot.limbs[1].device=/tmp/fake");
  const std::vector<Params> limbs = Params(root, "").child("robot").list("limbs");
  EXPECT_EQ(limbs.at(0).integer("port"), 18080);
  EXPECT_EQ(limbs.at(0).string("driver"), "realman");
  EXPECT_EQ(limbs.at(1).string("device"), "/tmp/fake");
  EXPECT_NE(config_error([&] { apply_override(root, "robot.limbs[2].port=1"); }).find("has no element 2"), std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "robot.limbs[x].port=1"); }).find("not key or key[index]"),
            std::string::npos);
  EXPECT_NE(config_error([&] { apply_override(root, "robot[0].port=1"); }).find("robot has no element 0"), std::string::npos);
}

}  // namespace
}  // namespace omni::robot
