// Where the robot tests find the tree and the build's tools, and their scratch folders.
// tests/CMakeLists.txt passes the tree (OMNI_SOURCE_DIR) and the tools' folder (OMNI_TOOLS_DIR).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace omni::robot::testing {

inline std::filesystem::path source_root() { return OMNI_SOURCE_DIR; }

inline std::filesystem::path golden_dir() { return source_root() / "tests" / "golden" / "omniadapt_tiny"; }

inline std::filesystem::path build_tool(const std::string& name) { return std::filesystem::path(OMNI_TOOLS_DIR) / name; }

// Scratch folders of this test process (a fresh, empty folder per name), removed when it exits.
struct ScratchFolders {
  std::vector<std::filesystem::path> paths;
  ~ScratchFolders() {
    std::error_code ignored;
    for (const auto& p : paths) std::filesystem::remove_all(p, ignored);
  }
};

inline std::filesystem::path scratch_dir(const std::string& name) {
  static ScratchFolders folders;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("omni_robot_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  folders.paths.push_back(dir);
  return dir;
}

}  // namespace omni::robot::testing
