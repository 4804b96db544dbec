// Inter-view consistency of the masks: each view's mask is compared with every other
// view's mask warped into it by the calibration homographies (the table plane seen by two
// cameras); a view whose mean IoU falls below min_iou has lost its object or hand and is
// re-segmented by the pipeline.
//
//   consistency:
//     min_iou: 0.65
//     masks: object               # which masks are compared: object | hand | keep (default object)
//     plane_to_view:              # per view: table-plane coordinates -> its pixels (3x3, row-major)
//       cam_high:  [h00, h01, h02, h10, h11, h12, h20, h21, h22]
//       cam_chest: [...]
//     pairs:                      # or/also per ordered pair: pixels of `from` -> pixels of `to`
//       - {from: cam_high, to: cam_chest, h: [...]}
//
// The homographies map the table plane, so only what lies on the table maps through them: a
// hand in the air shows parallax between two cameras. Hence the object masks by default.
// A pair given in `pairs` wins over the one composed from plane_to_view. A view with no
// homography to any other view is not checked (its mean IoU reads NaN). With no homography
// at all the check is off (the constructor says so once on stderr).
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/params.h"

namespace omni::robot {

class ViewConsistency {
 public:
  enum class Compared { kObject, kHand, kKeep };

  // `fallback`: what "masks" means when absent.
  ViewConsistency(const Params& consistency, const std::vector<std::string>& views,
                  Compared fallback = Compared::kObject);

  Compared compared() const { return compared_; }
  bool enabled() const { return enabled_; }
  double min_iou() const { return min_iou_; }

  // masks: one CV_8UC1 0/255 per view. Writes each view's mean IoU over its checked pairs
  // (NaN when it has none, or when every pair had empty masks on both sides) and whether it
  // is below min_iou. Only pixels that the other view can see (inside its warped image)
  // count. Pairs with a view marked in `ignore` (empty: none) are left out. No allocation
  // once the mask sizes have been seen.
  void check(std::span<const cv::Mat> masks, std::span<double> mean_iou, std::span<bool> below,
             std::span<const bool> ignore = {});

  // The homography from view `from`'s pixels to view `to`'s, if there is one.
  std::optional<cv::Matx33d> homography(std::size_t from, std::size_t to) const;

 private:
  struct Pair {
    std::size_t from = 0, to = 0;
    cv::Matx33d h;            // from-pixels -> to-pixels
    // Per `to` pixel (row-major): the `from` pixel it sees (nearest, row-major index), or -1
    // outside the `from` image. Built at the first masks of a size: the check is then a
    // table walk, with no OpenCV call (warpPerspective allocates per call).
    std::vector<std::int32_t> source;
    cv::Size from_size, to_size;
  };
  void prepare(Pair& pair, cv::Size from_size, cv::Size to_size);

  std::size_t num_views_ = 0;
  double min_iou_ = 0.65;
  bool enabled_ = false;
  Compared compared_ = Compared::kObject;
  std::vector<Pair> pairs_;
  std::vector<double> sum_;
  std::vector<int> count_;
};

}  // namespace omni::robot
