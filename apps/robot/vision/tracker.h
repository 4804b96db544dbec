// Later frames' masks: a tracker carries a view's masks from one frame to the next. One
// tracker per view (it keeps that view's previous frame). Kinds register by name
// (masking.tracker.kind):
//
//   tracker: {kind: flow,          # block-matching motion warp + morphological clean-up (default;
//                                  # allocation-free after the first frame of a size)
//             margin_px: 32,       # motion only on the masks' box grown by this much (a mask cannot move further per frame)
//             max_flow_pixels: 40000,   # the box is averaged down (whole factors) to at most this many pixels
//             block_px: 8,         # matched blocks (even, 4..32)
//             search_px: 8,        # the largest motion looked for per frame, in (averaged-down) pixels, plus 2
//             motion_penalty: 2,   # cost per pixel of motion: flat, ambiguous blocks stay still
//             open_px: 2, close_px: 2}   # clean-up disks
//   tracker: {kind: farneback,     # OpenCV's dense optical flow; allocates inside OpenCV every frame
//             margin_px: 32, max_flow_pixels: 40000,
//             pyr_scale: 0.5, levels: 2, winsize: 7, iterations: 3, poly_n: 5, poly_sigma: 1.2,
//             gaussian: true, open_px: 2, close_px: 2}
//   tracker: {kind: static}        # masks stay where they were (fixed cameras, still scenes)
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <span>

#include "core/params.h"
#include "core/registry.h"

namespace omni::robot {

class Tracker {
 public:
  virtual ~Tracker() = default;
  // `bgr` is a new reference frame (its masks were just segmented on it).
  virtual void reset(const cv::Mat& bgr) = 0;
  // Moves `masks` (CV_8UC1 0/255, made for the previous frame) onto `bgr`, the next frame
  // of the same size, in place; `bgr` becomes the previous frame. No allocation once sizes
  // (and the number of masks) are known, except inside OpenCV for "farneback".
  virtual void track(const cv::Mat& bgr, std::span<cv::Mat> masks) = 0;
};

using TrackerFactory = std::function<std::unique_ptr<Tracker>(const Params& params)>;
using TrackerRegistry = Registry<TrackerFactory>;

// One tracker of the mapping's "kind" (default "flow"); checks the mapping. Throws ConfigError.
std::unique_ptr<Tracker> make_tracker(const Params& params);

}  // namespace omni::robot
