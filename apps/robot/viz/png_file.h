// PNG pictures written as every output is (omni/durable_file.h): encoded in memory, then
// PATH.tmp, fsync, rename. Throws omni::Error naming the file.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace omni::robot {

void write_png(const std::string& path, const cv::Mat& image);

}  // namespace omni::robot
