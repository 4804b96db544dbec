// "farneback": dense optical flow (OpenCV's Farneback) from the current grey frame back to the previous
// one gives, for every current pixel, where it was; remapping the previous masks through it
// moves them onto the current frame. A morphological open + close removes the specks and
// holes the warp leaves.
//
// Speed: the flow is only needed where a mask can land, so it runs on the masks' bounding
// box grown by margin_px, downscaled so that it has at most max_flow_pixels pixels (a small
// hand far away gets full-resolution flow, a big one close to the wrist camera a coarser
// one). Every buffer is a window into a full-frame buffer allocated once, so a moving box
// never reallocates. OpenCV still allocates inside (the flow's pyramids and polynomial
// expansions, the morphology's filter engines) on every frame: the loop's default is the
// allocation-free "flow" tracker (block_motion_tracker.cpp); this one is the reference.
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

#include "vision/tracker.h"

namespace omni::robot {

namespace {

cv::Mat ellipse_kernel(std::int64_t radius) {
  if (radius <= 0) return {};
  const int size = 2 * static_cast<int>(radius) + 1;
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(size, size));
}

class FarnebackTracker final : public Tracker {
 public:
  explicit FarnebackTracker(const Params& params) {
    margin_ = static_cast<int>(params.integer("margin_px", 32));
    if (margin_ < 0 || margin_ > 1000) params.fail("margin_px", "must lie in 0..1000");
    max_pixels_ = static_cast<double>(params.integer("max_flow_pixels", 40000));
    if (!(max_pixels_ >= 1024 && max_pixels_ <= 1e8)) params.fail("max_flow_pixels", "must lie in 1024..1e8");
    pyr_scale_ = params.number("pyr_scale", 0.5);
    if (!(pyr_scale_ > 0 && pyr_scale_ < 1)) params.fail("pyr_scale", "must lie strictly between 0 and 1");
    levels_ = static_cast<int>(params.integer("levels", 2));
    if (levels_ < 1 || levels_ > 10) params.fail("levels", "must lie in 1..10");
    winsize_ = static_cast<int>(params.integer("winsize", 7));
    if (winsize_ < 3 || winsize_ > 101) params.fail("winsize", "must lie in 3..101");
    iterations_ = static_cast<int>(params.integer("iterations", 3));
    if (iterations_ < 1 || iterations_ > 20) params.fail("iterations", "must lie in 1..20");
    poly_n_ = static_cast<int>(params.integer("poly_n", 5));
    if (poly_n_ != 5 && poly_n_ != 7) params.fail("poly_n", "must be 5 or 7");
    poly_sigma_ = params.number("poly_sigma", 1.2);
    if (!(poly_sigma_ > 0 && poly_sigma_ < 5)) params.fail("poly_sigma", "must lie in (0, 5)");
    gaussian_ = params.flag("gaussian", true);
    const std::int64_t open_px = params.integer("open_px", 2), close_px = params.integer("close_px", 2);
    if (open_px < 0 || open_px > 30) params.fail("open_px", "must lie in 0..30");
    if (close_px < 0 || close_px > 30) params.fail("close_px", "must lie in 0..30");
    open_kernel_ = ellipse_kernel(open_px);
    close_kernel_ = ellipse_kernel(close_px);
  }

  void reset(const cv::Mat& bgr) override {
    allocate(bgr.size());
    cv::cvtColor(bgr, previous_, cv::COLOR_BGR2GRAY);
  }

  void track(const cv::Mat& bgr, std::span<cv::Mat> masks) override {
    if (previous_.size() != bgr.size()) {  // no reference frame yet, or the source changed size
      reset(bgr);
      return;
    }
    cv::cvtColor(bgr, current_, cv::COLOR_BGR2GRAY);
    cv::Rect box;
    for (const cv::Mat& mask : masks) box |= cv::boundingRect(mask);
    if (!box.empty()) {
      box = cv::Rect(box.x - margin_, box.y - margin_, box.width + 2 * margin_, box.height + 2 * margin_) &
            cv::Rect(0, 0, bgr.cols, bgr.rows);
      warp_masks(box, masks);
    }
    std::swap(previous_, current_);
  }

 private:
  void allocate(cv::Size size) {
    if (grid_.size() == size) return;
    previous_.create(size, CV_8UC1);
    current_.create(size, CV_8UC1);
    small_previous_.create(size, CV_8UC1);
    small_current_.create(size, CV_8UC1);
    small_flow_.create(size, CV_32FC2);
    flow_.create(size, CV_32FC2);
    map_.create(size, CV_32FC2);
    warped_.create(size, CV_8UC1);
    grid_.create(size, CV_32FC2);
    for (int y = 0; y < size.height; ++y) {
      cv::Vec2f* row = grid_.ptr<cv::Vec2f>(y);
      for (int x = 0; x < size.width; ++x) row[x] = cv::Vec2f(static_cast<float>(x), static_cast<float>(y));
    }
  }

  void warp_masks(const cv::Rect& box, std::span<cv::Mat> masks) {
    const double scale = std::min(1.0, std::sqrt(max_pixels_ / static_cast<double>(box.area())));
    const cv::Size small(std::max(8, static_cast<int>(std::lround(box.width * scale))),
                         std::max(8, static_cast<int>(std::lround(box.height * scale))));
    // Windows into the full-frame buffers: the right size, no reallocation.
    cv::Mat prev_small = small_previous_(cv::Rect(cv::Point(0, 0), small));
    cv::Mat cur_small = small_current_(cv::Rect(cv::Point(0, 0), small));
    cv::Mat flow_small = small_flow_(cv::Rect(cv::Point(0, 0), small));
    if (small == box.size()) {
      previous_(box).copyTo(prev_small);
      current_(box).copyTo(cur_small);
    } else {
      cv::resize(previous_(box), prev_small, small, 0, 0, cv::INTER_AREA);
      cv::resize(current_(box), cur_small, small, 0, 0, cv::INTER_AREA);
    }
    cv::calcOpticalFlowFarneback(cur_small, prev_small, flow_small, pyr_scale_, levels_, winsize_, iterations_, poly_n_,
                                 poly_sigma_, gaussian_ ? cv::OPTFLOW_FARNEBACK_GAUSSIAN : 0);
    // map = grid + flow in full-frame pixels: where each current pixel of the box was before.
    cv::Mat map = map_(box);
    if (small == box.size()) {
      cv::add(grid_(box), flow_small, map);
    } else {
      cv::Mat flow = flow_(box);
      cv::resize(flow_small, flow, box.size(), 0, 0, cv::INTER_LINEAR);
      cv::scaleAdd(flow, static_cast<double>(box.width) / small.width, grid_(box), map);
    }
    for (cv::Mat& mask : masks) {
      warped_.setTo(0);  // outside the box no mask can land (it is margin_px beyond every mask)
      cv::Mat warped_box = warped_(box);
      cv::remap(mask, warped_box, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
      cv::threshold(warped_, mask, 127, 255, cv::THRESH_BINARY);
      if (!open_kernel_.empty()) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, open_kernel_);
      if (!close_kernel_.empty()) cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, close_kernel_);
    }
  }

  int margin_ = 32;
  double max_pixels_ = 40000, pyr_scale_ = 0.5, poly_sigma_ = 1.2;
  int levels_ = 2, winsize_ = 7, iterations_ = 3, poly_n_ = 5;
  bool gaussian_ = true;
  cv::Mat open_kernel_, close_kernel_;
  cv::Mat previous_, current_;                          // grey frames, full resolution
  cv::Mat small_previous_, small_current_, small_flow_;  // flow-resolution windows live in these
  cv::Mat flow_, map_, grid_;                           // CV_32FC2, full frame
  cv::Mat warped_;
};

const TrackerRegistry::Registration registration{
    "farneback", [](const Params& params) -> std::unique_ptr<Tracker> { return std::make_unique<FarnebackTracker>(params); }};

}  // namespace

}  // namespace omni::robot
