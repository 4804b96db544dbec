// The config file loader: `extends` chains, section replacement, and its errors.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/config_file.h"
#include "core/params.h"
#include "test_files.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string config_error(const std::string& path) {
  try {
    load_config_file(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigFile, ExtendsReplacesWholeSectionsAndKeepsTheOthers) {
  const fs::path dir = testing::scratch_dir("config_extends");
  fs::create_directories(dir / "base");
  write(dir / "base" / "root.yaml", "rates: {camera_hz: 30, policy_hz: 30}\npolicy: {model: a.omni}\n");
  write(dir / "base" / "sim.yaml", "extends: root.yaml\nrobot: {limbs: [{driver: sim_arm}]}\n");
  write(dir / "real.yaml", "extends: base/sim.yaml\nrobot: {limbs: [{driver: realman}]}\nrates: {policy_hz: 15}\n");
  const YAML::Node root = load_config_file((dir / "real.yaml").string());
  const Params p(root, "");
  EXPECT_FALSE(p.has("extends"));
  EXPECT_EQ(p.child("robot").list("limbs").at(0).string("driver"), "realman");
  EXPECT_EQ(p.child("policy").string("model"), "a.omni");  // from two levels down
  // A section is replaced whole: camera_hz came with the base's rates and is gone.
  EXPECT_FALSE(p.child("rates").has("camera_hz"));
  EXPECT_EQ(p.child("rates").integer("policy_hz"), 15);
}

TEST(ConfigFile, EmptyFileIsAnEmptyMapping) {
  const fs::path dir = testing::scratch_dir("config_empty");
  write(dir / "empty.yaml", "");
  const YAML::Node root = load_config_file((dir / "empty.yaml").string());
  EXPECT_TRUE(root.IsMap());
  EXPECT_EQ(root.size(), 0u);
}

TEST(ConfigFile, ErrorsNameTheFileAndTheProblem) {
  const fs::path dir = testing::scratch_dir("config_errors");
  EXPECT_NE(config_error((dir / "missing.yaml").string()).find("missing.yaml: cannot read the file"), std::string::npos);
  write(dir / "syntax.yaml", "rates: {camera_hz: 30\npolicy: [\n");
  EXPECT_NE(config_error((dir / "syntax.yaml").string()).find("syntax.yaml: line "), std::string::npos);
  write(dir / "list.yaml", "- a\n- b\n");
  EXPECT_NE(config_error((dir / "list.yaml").string()).find("must be a mapping"), std::string::npos);
  write(dir / "a.yaml", "extends: b.yaml\n");
  write(dir / "b.yaml", "extends: a.yaml\n");
  EXPECT_NE(config_error((dir / "a.yaml").string()).find("cycle"), std::string::npos);
  write(dir / "self.yaml", "extends: self.yaml\n");
  EXPECT_NE(config_error((dir / "self.yaml").string()).find("cycle"), std::string::npos);
  write(dir / "bad_extends.yaml", "extends: [a, b]\n");
  EXPECT_NE(config_error((dir / "bad_extends.yaml").string()).find("extends: expected a file name"), std::string::npos);
  write(dir / "dangling.yaml", "extends: nowhere.yaml\n");
  EXPECT_NE(config_error((dir / "dangling.yaml").string()).find("nowhere.yaml: cannot read the file"), std::string::npos);
}

TEST(ConfigFile, DeepChainsStop) {
  const fs::path dir = testing::scratch_dir("config_deep");
  for (int i = 0; i < 12; ++i) write(dir / (std::to_string(i) + ".yaml"), "extends: " + std::to_string(i + 1) + ".yaml\n");
  write(dir / "12.yaml", "rates: {}\n");
  EXPECT_NE(config_error((dir / "0.yaml").string()).find("nested more than 8 deep"), std::string::npos);
}

}  // namespace
}  // namespace omni::robot
