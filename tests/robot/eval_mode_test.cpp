// omni-robot eval end to end on the tiny policy (untrained: the rates mean nothing, the
// machinery is what is checked): eval.json and its keys, one result per trial on the seeds
// asked for, the end-frame strip, and the same seeds giving the same result.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "loop_fixture.h"

namespace omni::robot {
namespace {

constexpr const char* kScene = R"(
cameras:
  - {name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}
scene: {name: train, seed: 3, width: 80, height: 64}
eval: {trials: 2, seed: 40, time_limit_s: 1.5, video_trials: 1}
)";

nlohmann::json run_eval_to(const std::filesystem::path& dir, const std::string& model) {
  std::string text = testing::loop_config(model) + kScene;
  YAML::Node root = YAML::Load(text);
  // loop_config's cameras are the test pattern; eval needs the synthetic scene's.
  root["cameras"] = YAML::Load(kScene)["cameras"];
  root["outputs"]["video"] = true;
  AppOptions options;
  options.output_dir = dir.string();
  options.quiet = true;
  EXPECT_EQ(run_eval(Params(root, ""), options), 0);
  return nlohmann::json::parse(testing::read_file(dir / "eval.json"));
}

TEST(EvalMode, WritesEveryTrialAndRepeatsOnTheSameSeeds) {
  const std::string model = testing::tiny_policy_model();
  ASSERT_FALSE(model.empty());
  const std::filesystem::path dir = testing::scratch_dir("eval");
  const nlohmann::json a = run_eval_to(dir / "a", model);
  for (const char* key : {"trials", "target", "pick", "success", "seeds", "per_trial", "model", "scene"}) {
    EXPECT_TRUE(a.contains(key)) << key;
  }
  EXPECT_EQ(a["trials"], 2);
  EXPECT_EQ(a["seeds"], nlohmann::json::array({40, 41}));
  EXPECT_EQ(a["scene"], "train");
  ASSERT_EQ(a["per_trial"].size(), 2u);
  int successes = 0;
  for (const auto& trial : a["per_trial"]) {
    for (const char* key : {"seed", "target", "pick", "success", "time_s"}) EXPECT_TRUE(trial.contains(key)) << key;
    EXPECT_LE(trial["time_s"].get<double>(), 1.5 + 1e-9);
    EXPECT_GT(trial["time_s"].get<double>(), 0.0);
    successes += trial["success"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(a["success"], successes);
  ASSERT_EQ(a["success_interval"].size(), 2u);  // 95% Wilson, [low, high]
  EXPECT_LE(a["success_interval"][0].get<double>(), a["success_interval"][1].get<double>());
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "trials.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "annotated.avi"));

  const nlohmann::json b = run_eval_to(dir / "b", model);
  EXPECT_EQ(a["per_trial"], b["per_trial"]) << "the same model and seeds gave another result";
}

TEST(EvalMode, RejectsAConfigWithoutAScene) {
  const std::string model = testing::tiny_policy_model();
  YAML::Node root = YAML::Load(testing::loop_config(model));
  AppOptions options;
  options.output_dir = testing::scratch_dir("eval_no_scene").string();
  options.quiet = true;
  EXPECT_THROW(run_eval(Params(root, ""), options), ConfigError);
}

}  // namespace
}  // namespace omni::robot
