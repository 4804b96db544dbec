// Relative paths in the config resolve against the config file's folder.
#pragma once

#include <filesystem>
#include <string>

namespace omni::robot {

// `path` as given when it is empty or absolute or when config_dir is empty, else config_dir/path.
inline std::string resolve_config_path(const std::string& config_dir, const std::string& path) {
  if (path.empty() || config_dir.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(config_dir) / path).string();
}

}  // namespace omni::robot
