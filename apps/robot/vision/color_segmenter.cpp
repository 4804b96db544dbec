// "color": a colour/box prompt. Each prompt keeps the pixels inside any of its HSV ranges
// (OpenCV's HSV: H 0..180, S and V 0..255), optionally only inside a per-view pixel box; a
// prompt with a box and no range keeps the box. Built-in ranges: "hand"/"skin" (skin tones)
// and "apple"/"red" (red, both ends of the hue circle).
//   segmenter: {kind: color, ranges: {hand: [5, 60, 80, 25, 220, 255]},     # h, s, v lo, then hi; 6 per range
//               boxes: {cam_high: {apple: [x, y, w, h]}}, open_px: 1}
#include <opencv2/imgproc.hpp>

#include <array>

#include "vision/mask_ops.h"
#include "vision/segmenter.h"

namespace omni::robot {

namespace {

using HsvRange = std::array<double, 6>;  // h, s, v low, then h, s, v high (inclusive)

std::vector<HsvRange> builtin_ranges(const std::string& prompt) {
  if (prompt == "hand" || prompt == "skin") return {{5, 60, 80, 25, 220, 255}};
  if (prompt == "apple" || prompt == "red") return {{0, 120, 70, 8, 255, 255}, {170, 120, 70, 180, 255, 255}};
  return {};
}

// Zeroes every pixel of `mask` outside `box` (which lies inside the mask).
void clear_outside(cv::Mat& mask, const cv::Rect& box) {
  if (box.empty()) {
    mask.setTo(0);
    return;
  }
  mask.rowRange(0, box.y).setTo(0);
  mask.rowRange(box.y + box.height, mask.rows).setTo(0);
  mask(cv::Rect(0, box.y, box.x, box.height)).setTo(0);
  mask(cv::Rect(box.x + box.width, box.y, mask.cols - box.x - box.width, box.height)).setTo(0);
}

class ColorSegmenter final : public Segmenter {
 public:
  ColorSegmenter(const Params& params, const SegmenterContext& context)
      : ranges_(context.prompts.size()), boxes_(context.views.size(), std::vector<cv::Rect>(context.prompts.size())) {
    const Params ranges = params.child("ranges");
    for (std::size_t p = 0; p < context.prompts.size(); ++p) {
      const std::string& prompt = context.prompts[p];
      if (!ranges.has(prompt)) {
        ranges_[p] = builtin_ranges(prompt);
        continue;
      }
      const std::vector<double> flat = ranges.numbers(prompt);
      if (flat.empty() || flat.size() % 6 != 0) {
        ranges.fail(prompt, "expected HSV ranges of 6 numbers each: [h_lo, s_lo, v_lo, h_hi, s_hi, v_hi, ...]");
      }
      for (std::size_t i = 0; i < flat.size(); i += 6) {
        HsvRange r;
        for (std::size_t k = 0; k < 6; ++k) {
          r[k] = flat[i + k];
          const double max = (k % 3 == 0) ? 180 : 255;
          if (!(r[k] >= 0 && r[k] <= max)) ranges.fail(prompt, "HSV bounds must lie in H 0..180, S and V 0..255");
        }
        ranges_[p].push_back(r);
      }
    }
    ranges.reject_unknown();

    const Params boxes = params.child("boxes");
    for (std::size_t v = 0; v < context.views.size(); ++v) {
      if (!boxes.has(context.views[v])) continue;
      const Params per_prompt = boxes.child(context.views[v]);
      for (std::size_t p = 0; p < context.prompts.size(); ++p) {
        if (!per_prompt.has(context.prompts[p])) continue;
        const std::vector<double> b = per_prompt.numbers(context.prompts[p]);
        if (b.size() != 4 || !(b[2] > 0 && b[3] > 0)) per_prompt.fail(context.prompts[p], "expected a box [x, y, w, h] with w, h > 0");
        boxes_[v][p] = cv::Rect(static_cast<int>(b[0]), static_cast<int>(b[1]), static_cast<int>(b[2]), static_cast<int>(b[3]));
      }
      per_prompt.reject_unknown();
    }
    boxes.reject_unknown();

    for (std::size_t p = 0; p < context.prompts.size(); ++p) {
      bool boxed = false;
      for (const auto& view_boxes : boxes_) boxed = boxed || !view_boxes[p].empty();
      if (ranges_[p].empty() && !boxed) {
        ranges.fail(context.prompts[p], "no colour range for this prompt (built in: hand, skin, apple, red) and no box");
      }
    }

    const std::int64_t open_px = params.integer("open_px", 1);
    if (open_px < 0 || open_px > 50) params.fail("open_px", "must lie in 0..50");
    open_ = DiskMorphology(static_cast<int>(open_px));
  }

  void segment(std::size_t view, const cv::Mat& bgr, std::span<cv::Mat> masks) override {
    cv::cvtColor(bgr, hsv_, cv::COLOR_BGR2HSV);
    for (std::size_t p = 0; p < masks.size(); ++p) {
      cv::Mat& mask = masks[p];
      mask.create(bgr.size(), CV_8UC1);
      const cv::Rect box = boxes_[view][p] & cv::Rect(0, 0, bgr.cols, bgr.rows);
      if (ranges_[p].empty()) {
        mask.setTo(0);
        mask(box).setTo(255);
        continue;
      }
      // (cv::inRange, with the bounds inclusive; our loop: no per-call allocation.)
      for (int y = 0; y < hsv_.rows; ++y) {
        const std::uint8_t* hsv = hsv_.ptr(y);
        std::uint8_t* out = mask.ptr(y);
        for (int x = 0; x < hsv_.cols; ++x, hsv += 3) {
          bool inside = false;
          for (const HsvRange& r : ranges_[p]) {
            inside = inside || (hsv[0] >= r[0] && hsv[0] <= r[3] && hsv[1] >= r[1] && hsv[1] <= r[4] && hsv[2] >= r[2] && hsv[2] <= r[5]);
          }
          out[x] = inside ? 255 : 0;
        }
      }
      if (!boxes_[view][p].empty()) clear_outside(mask, box);
      if (open_.radius() > 0) open_.open(mask);
    }
  }

 private:
  std::vector<std::vector<HsvRange>> ranges_;  // per prompt; empty: box only
  std::vector<std::vector<cv::Rect>> boxes_;   // [view][prompt]; empty rect: no box
  DiskMorphology open_{0};  // our disk (for open_px 1 the same cross as MORPH_ELLIPSE 3x3)
  cv::Mat hsv_;
};

const SegmenterRegistry::Registration registration{
    "color", [](const Params& params, const SegmenterContext& context) -> std::unique_ptr<Segmenter> {
      return std::make_unique<ColorSegmenter>(params, context);
    }};

}  // namespace

}  // namespace omni::robot
