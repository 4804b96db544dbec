// The committed tiny OmniAdapt policy (tests/golden/omniadapt_tiny/act.onnx: 2 views
// cam_high, cam_wrist at 32x40, 13-D state/action, chunk 4, tasks task_a/task_b, a
// spatial_attention output) converted once per test process with the build's omni-convert.
// tests/CMakeLists.txt passes the tree (OMNI_SOURCE_DIR) and the tools' folder (OMNI_TOOLS_DIR).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "test_files.h"

namespace omni::robot::testing {

// Path of the converted tiny policy; fails the test when omni-convert is not built.
inline std::string tiny_policy_model() {
  static const std::string path = [] {
    const std::filesystem::path out = scratch_dir("model") / "tiny_act.omni";
    const std::filesystem::path convert = build_tool("omni-convert");
    if (!std::filesystem::exists(convert)) return std::string();
    const std::string command = "'" + convert.string() + "' '" + (golden_dir() / "act.onnx").string() + "' -o '" +
                                out.string() + "' > /dev/null";
    if (std::system(command.c_str()) != 0) return std::string();
    return out.string();
  }();
  if (path.empty()) ADD_FAILURE() << "cannot convert the tiny policy: build omni-convert (" << build_tool("omni-convert") << ")";
  return path;
}

}  // namespace omni::robot::testing
