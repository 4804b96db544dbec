// A temporary file path of this test alone: TempDir()/<suite>.<test>_<pid>_<name>, so tests
// of one binary that ctest runs in parallel (or the same test run twice at once) never share
// a file.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace omni::testing {

inline std::string temp_path(const std::string& name) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string owner = test ? std::string(test->test_suite_name()) + "." + test->name() : "no_test";
  return ::testing::TempDir() + "/" + owner + "_" + std::to_string(::getpid()) + "_" + name;
}

}  // namespace omni::testing
