// The paper's image path, per tick: mask every view (segment the first frame, track the
// later ones, re-segment a view whose mask disagrees with the other views), then resize and
// pack the masked views into the policy's image input (uint8 RGB [N, 3, H, W]).
//
//   masking:                     # the config section this reads
//     mode: background           # background (keep hand + object: the paper's best) | object | hand | none
//     hand_dilation_px: 15       # hand masks grow by a disk of this radius
//     segmenter: {kind: color, ...}   # mask image | color/box prompt | model file (our runtime)
//     tracker: {kind: flow, ...}      # block-matching motion warp + morphological clean-up (vision/tracker.h)
//     consistency: {min_iou: 0.65, homographies: ...}
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "camera/frame.h"
#include "core/params.h"

namespace omni::robot {

class ImagePipeline {
 public:
  // masking: the config's masking section; prompts: what to keep, from the task interpreter
  // (e.g. {"hand", "apple"}); views: camera names in the model's order; height/width: the
  // model's image size; view_prompts: per view, the prompts (of `prompts`) that view keeps
  // (the interpreter's answer per view; empty: every view keeps every prompt). Throws
  // ConfigError for a bad section.
  ImagePipeline(const Params& masking, std::vector<std::string> prompts, std::vector<std::string> views,
                int height, int width, const std::string& config_dir,
                const std::vector<std::vector<std::string>>& view_prompts = {});
  ~ImagePipeline();
  ImagePipeline(ImagePipeline&&) noexcept;
  ImagePipeline& operator=(ImagePipeline&&) noexcept;

  // One synchronized set of frames (views.size() of them, in the model's view order) ->
  // `out` (views * 3 * height * width bytes, RGB planes per view). Frames may be any size.
  // No heap allocation once the frame sizes have been seen.
  void process(std::span<const Frame> frames, std::span<std::uint8_t> out);

  // The current keep-mask of a view (CV_8UC1 0/255, the frame's size), for overlays.
  const cv::Mat& mask(std::size_t view) const;

  struct Counters {
    std::uint64_t frames = 0;             // process() calls
    std::uint64_t segmentations = 0;      // first-frame segmentations
    std::uint64_t reinitializations = 0;  // views re-segmented by the consistency check
    std::vector<double> last_mean_iou;    // per view, at the last check
  };
  const Counters& counters() const;

  // Forget the masks: the next process() segments every view again (a new episode).
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni::robot
