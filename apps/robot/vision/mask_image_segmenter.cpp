// "mask_image": masks drawn (or exported) beforehand, one binary PNG per view and prompt
// (nonzero = keep), or under the key "all" one per view for every prompt. Resized
// (nearest) to the frame.
//   segmenter: {kind: mask_image, masks: {cam_high: {hand: high_hand.png, apple: high_apple.png},
//                                         cam_wrist: {all: wrist_keep.png}}}
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config_path.h"
#include "vision/segmenter.h"

namespace omni::robot {

namespace {

cv::Mat read_mask(const Params& params, std::string_view key, const std::string& path) {
  cv::Mat grey = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (grey.empty()) params.fail(key, "cannot read the mask image '" + path + "'");
  cv::Mat binary;
  cv::threshold(grey, binary, 0, 255, cv::THRESH_BINARY);
  return binary;
}

class MaskImageSegmenter final : public Segmenter {
 public:
  MaskImageSegmenter(const Params& params, const SegmenterContext& context) : masks_(context.views.size()) {
    const Params masks = params.child("masks");
    for (std::size_t v = 0; v < context.views.size(); ++v) {
      const std::string& view = context.views[v];
      if (!masks.has(view)) masks.fail(view, "no masks for this view (expected {<prompt>: file.png, ...} or {all: file.png})");
      const Params files = masks.child(view);
      if (files.has("all")) {
        const cv::Mat all = read_mask(files, "all", resolve_config_path(context.config_dir, files.string("all")));
        masks_[v].assign(context.prompts.size(), all);
      } else {
        for (const std::string& prompt : context.prompts) {
          if (!files.has(prompt)) files.fail(prompt, "no mask file for this prompt");
          masks_[v].push_back(read_mask(files, prompt, resolve_config_path(context.config_dir, files.string(prompt))));
        }
      }
      files.reject_unknown();
    }
    masks.reject_unknown();
  }

  void segment(std::size_t view, const cv::Mat& bgr, std::span<cv::Mat> out) override {
    for (std::size_t p = 0; p < out.size(); ++p) {
      const cv::Mat& source = masks_[view][p];
      if (source.size() == bgr.size()) {
        source.copyTo(out[p]);
      } else {
        cv::resize(source, out[p], bgr.size(), 0, 0, cv::INTER_NEAREST);
      }
    }
  }

 private:
  std::vector<std::vector<cv::Mat>> masks_;  // [view][prompt]
};

const SegmenterRegistry::Registration registration{
    "mask_image", [](const Params& params, const SegmenterContext& context) -> std::unique_ptr<Segmenter> {
      return std::make_unique<MaskImageSegmenter>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
