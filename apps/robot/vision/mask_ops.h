// What the policy sees of each view: the hand (grown by a disk, so the fingers' surroundings
// and the contact stay visible), the object, both (the paper's best, "background": the
// background goes black) or everything.
//
// The morphology here is our own (OpenCV's cv::dilate/erode build a filter engine and its
// buffers on every call): exact Euclidean disks, computed on the mask's bounding box only,
// into buffers allocated at the first mask of a size.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

#include "core/params.h"

namespace omni::robot {

enum class MaskMode {
  kBackground,  // keep hand (dilated) + object
  kObject,      // keep the object(s)
  kHand,        // keep the hand (dilated)
  kNone,        // keep everything (no masking at all)
};

// params[key] as one of "background", "object", "hand", "none" (default background).
MaskMode parse_mask_mode(const Params& params, std::string_view key);

// The disk of radius r exactly: {(dx, dy) : dx^2 + dy^2 <= r^2}, CV_8UC1 of size 2r+1. (Not
// cv::MORPH_ELLIPSE: that one rounds each row's half-width up to half a pixel past r, 729
// pixels for r = 15 instead of the disk's 709.)
cv::Mat disk_kernel(int radius);

// The bounding box of a CV_8UC1 mask's nonzero pixels (empty when there are none).
cv::Rect nonzero_bounds(const cv::Mat& mask);

// Dilation, erosion, opening and closing of CV_8UC1 masks (nonzero = set) by the disk of a
// fixed radius; outputs are 0/255 of the input's size. Outside the image nothing is set (a
// dilation does not grow in from the border, an erosion does not eat in from it, as
// OpenCV's defaults). No allocation once a mask size has been seen.
class DiskMorphology {
 public:
  explicit DiskMorphology(int radius);
  int radius() const { return radius_; }
  // `out` must not alias `in`.
  void dilate(const cv::Mat& in, cv::Mat& out);
  void erode(const cv::Mat& in, cv::Mat& out);
  // In place.
  void open(cv::Mat& mask);
  void close(cv::Mat& mask);

 private:
  // Checks the masks, clears `out` and finds the set pixels' bounds; false when that already
  // is the answer (no set pixel, or radius 0: `out` is the binarized input).
  bool prepare(const cv::Mat& in, cv::Mat& out, const char* what, cv::Rect& box);
  // For rows and columns of `rows_cols`: distance_(y, x) = the distance along row y to the
  // nearest pixel of that row (within the rectangle) that is set (`set` true) or clear.
  void row_distances(const cv::Mat& in, const cv::Rect& rows_cols, bool set);
  // out(y, x) for (y, x) in `target`: 255 when some source row sy of `sources` has
  // distance_(sy, x) <= the disk's half-width at |sy - y| (`hit`), else 0; `invert` swaps.
  void disk_any(const cv::Rect& sources, const cv::Rect& target, bool invert, cv::Mat& out);

  int radius_;
  std::vector<int> half_width_;  // per |dy| <= radius: the disk's row half-width
  cv::Mat distance_;             // CV_8UC1, capped at 255 (> any radius)
  cv::Mat temporary_;            // open/close's middle image
};

// Grows a mask by a disk of a fixed radius: every pixel within Euclidean distance r of a set
// pixel is set. Works on the mask's bounding box only (the hand is usually small), into a
// reused output.
class MaskDilation {
 public:
  explicit MaskDilation(int radius) : morphology_(radius) {}
  int radius() const { return morphology_.radius(); }
  // `out` becomes CV_8UC1 0/255 of the mask's size; `out` must not alias `mask`.
  void apply(const cv::Mat& mask, cv::Mat& out) { morphology_.dilate(mask, out); }

 private:
  DiskMorphology morphology_;
};

// The keep-mask for a mode from the (dilated) hand and object masks (either may be empty
// for a mode that does not use it); CV_8UC1 0/255 of `size`, reused.
void compose_keep_mask(MaskMode mode, const cv::Mat& hand, const cv::Mat& object, cv::Size size, cv::Mat& keep);

// Every byte of a CV_8UC1 image set to `value` (no allocation, unlike cv::Mat::setTo's dispatch).
void fill_mask(cv::Mat& mask, std::uint8_t value);

// a |= b, both CV_8UC1 of one size (no allocation, unlike cv::bitwise_or's dispatch).
void or_into(cv::Mat& a, const cv::Mat& b);

}  // namespace omni::robot
