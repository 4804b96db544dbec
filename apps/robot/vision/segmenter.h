// First-frame masks: given a view's frame and a prompt (what to keep: "hand", "apple"),
// a segmenter returns the prompt's pixels. Kinds register by name (masking.segmenter.kind):
//
//   segmenter: {kind: mask_image, masks: {cam_high: {hand: masks/high_hand.png, apple: masks/high_apple.png},
//                                         cam_wrist: masks/wrist_keep.png}}   # a string: one mask for every prompt
//   segmenter: {kind: color,                       # HSV ranges (OpenCV: H 0..180, S, V 0..255)
//               ranges: {hand: [8, 60, 100, 25, 210, 255], apple: [0, 120, 70, 6, 255, 255, 170, 120, 70, 180, 255, 255]},
//               boxes: {cam_high: {apple: [x, y, w, h]}},   # optional: keep only inside the box
//               open_px: 1}                        # speckle removal (0: none)
//   segmenter: {kind: model, file: seg.omni, channels: [hand, apple], threshold: 0.5, logits: true,
//               input: images, output: masks, threads: 1}
//
// Defaults of "color": hand = skin, apple/red = red (both hue ends), and a box-only prompt
// (a prompt with a box and no range) keeps the box itself.
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/params.h"
#include "core/registry.h"

namespace omni::robot {

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  // The pixels of every prompt in `bgr` (view index `view`, in SegmenterContext::views
  // order): masks[i] (SegmenterContext::prompts order) becomes CV_8UC1 0/255 of the frame's
  // size, reused when it already is. All prompts at once: a model runs once per frame.
  virtual void segment(std::size_t view, const cv::Mat& bgr, std::span<cv::Mat> masks) = 0;
};

struct SegmenterContext {
  std::vector<std::string> views;    // camera names, the pipeline's view order
  std::vector<std::string> prompts;  // every prompt segment() will be asked for
  std::string config_dir;            // relative paths resolve against it
};

using SegmenterFactory = std::function<std::unique_ptr<Segmenter>(const Params& params, const SegmenterContext& context)>;
using SegmenterRegistry = Registry<SegmenterFactory>;

// Builds the segmenter the mapping's "kind" names (default "color"); checks the mapping
// (reject_unknown). Throws ConfigError.
std::unique_ptr<Segmenter> make_segmenter(const Params& params, const SegmenterContext& context);

}  // namespace omni::robot
