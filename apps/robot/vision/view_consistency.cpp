#include "vision/view_consistency.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include "omni/error.h"

namespace omni::robot {

namespace {

cv::Matx33d read_homography(const Params& params, std::string_view key) {
  const std::vector<double> v = params.numbers(key);
  if (v.size() != 9) params.fail(key, "expected 9 numbers (a 3x3 homography, row-major), got " + std::to_string(v.size()));
  cv::Matx33d h;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(v[static_cast<std::size_t>(i)])) params.fail(key, "must be finite numbers");
    h.val[i] = v[static_cast<std::size_t>(i)];
  }
  if (std::abs(cv::determinant(h)) < 1e-12) params.fail(key, "is singular");
  return h;
}

std::size_t view_index(const Params& params, std::string_view key, const std::vector<std::string>& views) {
  const std::string name = params.string(key);
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i] == name) return i;
  }
  std::string known;
  for (const std::string& v : views) known += (known.empty() ? "" : ", ") + v;
  params.fail(key, "'" + name + "' is not a view (views: " + known + ")");
}

}  // namespace

ViewConsistency::ViewConsistency(const Params& consistency, const std::vector<std::string>& views, Compared fallback)
    : num_views_(views.size()), sum_(views.size()), count_(views.size()) {
  min_iou_ = consistency.number("min_iou", 0.65);
  if (!(min_iou_ >= 0 && min_iou_ <= 1)) consistency.fail("min_iou", "must lie in 0..1");
  const char* names[] = {"object", "hand", "keep"};
  const std::string compared = consistency.choice("masks", {"object", "hand", "keep"}, names[static_cast<int>(fallback)]);
  compared_ = compared == "object" ? Compared::kObject : compared == "hand" ? Compared::kHand : Compared::kKeep;

  const Params plane = consistency.child("plane_to_view");
  std::vector<std::optional<cv::Matx33d>> to_view(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (plane.has(views[v])) to_view[v] = read_homography(plane, views[v]);
  }
  plane.reject_unknown();

  const auto add_pair = [&](std::size_t from, std::size_t to, const cv::Matx33d& h) {
    for (Pair& p : pairs_) {
      if (p.from == from && p.to == to) {
        p.h = h;
        return;
      }
    }
    Pair p;
    p.from = from;
    p.to = to;
    p.h = h;
    pairs_.push_back(p);
  };
  for (std::size_t a = 0; a < views.size(); ++a) {
    for (std::size_t b = 0; b < views.size(); ++b) {
      if (a != b && to_view[a] && to_view[b]) add_pair(a, b, (*to_view[b]) * to_view[a]->inv());
    }
  }
  for (const Params& pair : consistency.list("pairs")) {
    const std::size_t from = view_index(pair, "from", views), to = view_index(pair, "to", views);
    if (from == to) pair.fail("to", "must differ from 'from'");
    add_pair(from, to, read_homography(pair, "h"));
    pair.reject_unknown();
  }
  consistency.reject_unknown();
  enabled_ = !pairs_.empty() && min_iou_ > 0;
  if (!enabled_) {
    std::cerr << (consistency.path().empty() ? "consistency" : consistency.path())
              << ": no calibration homographies configured; the inter-view mask check is off\n";
  }
}

std::optional<cv::Matx33d> ViewConsistency::homography(std::size_t from, std::size_t to) const {
  for (const Pair& p : pairs_) {
    if (p.from == from && p.to == to) return p.h;
  }
  return std::nullopt;
}

void ViewConsistency::prepare(Pair& pair, cv::Size from_size, cv::Size to_size) {
  if (pair.from_size == from_size && pair.to_size == to_size) return;
  // What warpPerspective's INTER_NEAREST samples: the inverse homography, rounded.
  const cv::Matx33d inverse = pair.h.inv();
  pair.source.assign(static_cast<std::size_t>(to_size.area()), -1);
  for (int y = 0; y < to_size.height; ++y) {
    for (int x = 0; x < to_size.width; ++x) {
      const cv::Vec3d p = inverse * cv::Vec3d(x, y, 1);
      if (!(std::abs(p[2]) > 1e-12)) continue;
      const double sx = p[0] / p[2], sy = p[1] / p[2];
      if (!(sx > -1e6 && sx < 1e6 && sy > -1e6 && sy < 1e6)) continue;
      const int ix = cvRound(sx), iy = cvRound(sy);
      if (ix < 0 || iy < 0 || ix >= from_size.width || iy >= from_size.height) continue;
      pair.source[static_cast<std::size_t>(y) * static_cast<std::size_t>(to_size.width) + static_cast<std::size_t>(x)] =
          iy * from_size.width + ix;
    }
  }
  pair.from_size = from_size;
  pair.to_size = to_size;
}

void ViewConsistency::check(std::span<const cv::Mat> masks, std::span<double> mean_iou, std::span<bool> below,
                            std::span<const bool> ignore) {
  std::fill(sum_.begin(), sum_.end(), 0.0);
  std::fill(count_.begin(), count_.end(), 0);
  for (Pair& pair : pairs_) {
    if (!ignore.empty() && (ignore[pair.from] || ignore[pair.to])) continue;
    const cv::Mat& from = masks[pair.from];
    const cv::Mat& to = masks[pair.to];
    if (from.type() != CV_8UC1 || to.type() != CV_8UC1 || !from.isContinuous() || !to.isContinuous()) {
      throw Error("view consistency: masks must be continuous CV_8UC1 images");
    }
    prepare(pair, from.size(), to.size());
    // Only `to` pixels the `from` view covers count; there, warped = from[source].
    long both = 0, either = 0;
    const std::uint8_t* f = from.ptr();
    const std::uint8_t* t = to.ptr();
    const std::int32_t* source = pair.source.data();
    const std::size_t n = pair.source.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t s = source[i];
      if (s < 0) continue;
      const bool a = f[s] != 0, b = t[i] != 0;
      both += a && b;
      either += a || b;
    }
    if (either == 0) continue;  // nothing to compare in this pair
    sum_[pair.to] += static_cast<double>(both) / static_cast<double>(either);
    ++count_[pair.to];
  }
  for (std::size_t v = 0; v < num_views_; ++v) {
    mean_iou[v] = count_[v] > 0 ? sum_[v] / count_[v] : std::numeric_limits<double>::quiet_NaN();
    below[v] = count_[v] > 0 && mean_iou[v] < min_iou_;
  }
}

}  // namespace omni::robot
