#include "core/config_file.h"

#include <filesystem>
#include <vector>

#include "core/params.h"

namespace omni::robot {

namespace {

constexpr int kMaxExtendsDepth = 8;

YAML::Node load_one(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot read the file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (root.IsNull()) return YAML::Node(YAML::NodeType::Map);  // an empty file: every section default
  if (!root.IsMap()) throw ConfigError(path + ": the top level must be a mapping of sections");
  return root;
}

YAML::Node load_chain(const std::filesystem::path& path, std::vector<std::filesystem::path>& chain) {
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(path);
  for (const auto& seen : chain) {
    if (seen == canonical) throw ConfigError(path.string() + ": extends itself (a cycle of 'extends')");
  }
  if (static_cast<int>(chain.size()) >= kMaxExtendsDepth) {
    throw ConfigError(path.string() + ": 'extends' is nested more than " + std::to_string(kMaxExtendsDepth) + " deep");
  }
  chain.push_back(canonical);
  YAML::Node root = load_one(path.string());
  const YAML::Node extends = root["extends"];
  if (!extends.IsDefined()) return root;
  if (!extends.IsScalar() || extends.Scalar().empty()) throw ConfigError(path.string() + ": extends: expected a file name");
  std::filesystem::path base_path = extends.Scalar();
  if (base_path.is_relative()) base_path = path.parent_path() / base_path;
  YAML::Node merged = load_chain(base_path, chain);
  for (const auto& section : root) {
    const std::string key = section.first.Scalar();
    if (key != "extends") merged[key] = section.second;
  }
  return merged;
}

}  // namespace

YAML::Node load_config_file(const std::string& path) {
  std::vector<std::filesystem::path> chain;
  return load_chain(path, chain);
}

}  // namespace omni::robot
