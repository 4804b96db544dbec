// The Policy wrapper over the real tiny OmniAdapt export: metadata, task and DABN mode from
// the config, the actions against PyTorch's (the golden vectors), and clear errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "omni/npy.h"
#include "policy/policy.h"
#include "tiny_policy.h"

namespace omni::robot {
namespace {

using testing::golden_dir;
using testing::tiny_policy_model;

Params policy_section(const std::string& yaml) { return Params(YAML::Load(yaml), "policy"); }

std::string config_error(const std::string& yaml) {
  try {
    Policy p(policy_section(yaml), "");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Feeds the golden inputs and runs; max |actions - expected| relative to max(1, max|expected|).
double golden_error(Policy& policy, const std::string& expected_file) {
  const NpyArray images = read_npy((golden_dir() / "images.npy").string());
  const NpyArray qpos = read_npy((golden_dir() / "qpos.npy").string());
  const NpyArray expected = read_npy((golden_dir() / expected_file).string());
  EXPECT_EQ(images.data.size(), policy.images().size());
  std::copy(images.data.begin(), images.data.end(), policy.images().begin());
  std::memcpy(policy.state().data(), qpos.data.data(), policy.state().size_bytes());
  policy.run();
  const float* want = reinterpret_cast<const float*>(expected.data.data());
  double err = 0, scale = 1;
  for (std::size_t i = 0; i < policy.actions().size(); ++i) {
    err = std::max(err, static_cast<double>(std::abs(policy.actions()[i] - want[i])));
    scale = std::max(scale, static_cast<double>(std::abs(want[i])));
  }
  return err / scale;
}

TEST(Policy, ReadsTheMetadata) {
  const std::string model = tiny_policy_model();
  ASSERT_FALSE(model.empty());
  Policy policy(policy_section("model: " + model), "");
  const PolicyInfo& info = policy.info();
  EXPECT_EQ(info.camera_names, (std::vector<std::string>{"cam_high", "cam_wrist"}));
  EXPECT_EQ(info.image_height, 32);
  EXPECT_EQ(info.image_width, 40);
  EXPECT_EQ(info.state_dim, 13);
  EXPECT_EQ(info.action_dim, 13);
  EXPECT_EQ(info.chunk_size, 4);
  EXPECT_EQ(info.task_names, (std::vector<std::string>{"task_a", "task_b"}));
  EXPECT_EQ(info.attention_height, 1);
  EXPECT_EQ(info.attention_width, 2);
  EXPECT_EQ(policy.images().size(), 2u * 3 * 32 * 40);
  EXPECT_EQ(policy.state().size(), 13u);
  EXPECT_EQ(policy.actions().size(), 4u * 13);
  EXPECT_EQ(policy.spatial_attention().size(), 2u * 1 * 2);
}

TEST(Policy, MatchesPyTorchPerTask) {
  const std::string model = tiny_policy_model();
  ASSERT_FALSE(model.empty());
  // Tolerance of the golden manifest: 1e-4 relative to max(1, max |expected|).
  Policy a(policy_section("{model: " + model + ", task: task_a}"), "");
  EXPECT_LE(golden_error(a, "act_task0_actions.npy"), 1e-4);
  Policy b(policy_section("{model: " + model + ", task: task_b, threads: 2}"), "");
  EXPECT_LE(golden_error(b, "act_task1_actions.npy"), 1e-4);
  // Without a task the first of task_names is used.
  Policy first(policy_section("model: " + model), "");
  EXPECT_LE(golden_error(first, "act_task0_actions.npy"), 1e-4);
}

TEST(Policy, AdaptModeNormalizesWithTheFrame) {
  const std::string model = tiny_policy_model();
  ASSERT_FALSE(model.empty());
  Policy frozen(policy_section("{model: " + model + ", task: task_a, dabn: freeze}"), "");
  Policy adapt(policy_section("{model: " + model + ", task: task_a, dabn: adapt}"), "");
  golden_error(frozen, "act_task0_actions.npy");
  golden_error(adapt, "act_task0_actions.npy");
  double diff = 0;
  for (std::size_t i = 0; i < frozen.actions().size(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(frozen.actions()[i] - adapt.actions()[i])));
  }
  EXPECT_GT(diff, 1e-4);  // batch statistics differ from the trained ones
}

TEST(Policy, RelativeModelPathsResolveAgainstTheConfigFolder) {
  const std::string model = tiny_policy_model();
  ASSERT_FALSE(model.empty());
  const std::filesystem::path p(model);
  Policy policy(policy_section("model: " + p.filename().string()), p.parent_path().string());
  EXPECT_EQ(policy.info().chunk_size, 4);
}

TEST(Policy, ConfigErrorsNameTheKey) {
  const std::string model = tiny_policy_model();
  ASSERT_FALSE(model.empty());
  EXPECT_EQ(config_error("{}"), "policy.model: missing (expected a string)");
  EXPECT_EQ(config_error("model: /nonexistent/p.omni"), "policy.model: no such file: /nonexistent/p.omni");
  const std::string unknown_task = config_error("{model: " + model + ", task: juggle}");
  EXPECT_EQ(unknown_task.rfind("policy.task: ", 0), 0u) << unknown_task;
  EXPECT_NE(unknown_task.find("task_a"), std::string::npos) << unknown_task;  // the known names
  EXPECT_EQ(config_error("{model: " + model + ", dabn: warm}"), "policy.dabn: 'warm' is not one of: freeze, adapt");
  EXPECT_EQ(config_error("{model: " + model + ", threads: 0}"), "policy.threads: must be from 1 to 256");
  EXPECT_EQ(config_error("{model: " + model + ", tsk: task_a}"), "unknown config key(s): policy.tsk");
}

TEST(Policy, AModelWithoutPolicyMetadataIsRefused) {
  // omni-demo-model writes a small classifier: a valid model file, but no policy.
  const std::filesystem::path demo = testing::build_tool("omni-demo-model");
  ASSERT_TRUE(std::filesystem::exists(demo)) << "build omni-demo-model";
  const std::filesystem::path out = testing::scratch_dir("policy") / "classifier.omni";
  ASSERT_EQ(std::system(("'" + demo.string() + "' -o '" + out.string() + "' > /dev/null").c_str()), 0);
  try {
    Policy p(policy_section("model: " + out.string()), "");
    FAIL() << "a classifier was accepted as a policy";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("has no 'camera_names'"), std::string::npos) << what;
    EXPECT_NE(what.find(out.string()), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace omni::robot
