// One image of one view, as the capture stage hands it on.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

#include "core/clock.h"

namespace omni::robot {

struct Frame {
  cv::Mat bgr;                 // CV_8UC3, BGR (OpenCV's order); reused from grab to grab
  Nanos stamp = 0;             // capture time on the loop's clock
  std::uint64_t sequence = 0;  // per camera, counts up from 0 for each delivered frame
};

}  // namespace omni::robot
