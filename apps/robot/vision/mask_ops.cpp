#include "vision/mask_ops.h"

#include <algorithm>
#include <cstring>

#include "omni/error.h"

namespace omni::robot {

namespace {

// 255 where `in` is nonzero inside `box`, 0 elsewhere (radius 0).
void binarize_into(const cv::Mat& in, const cv::Rect& box, cv::Mat& out) {
  for (int y = box.y; y < box.y + box.height; ++y) {
    const std::uint8_t* s = in.ptr(y);
    std::uint8_t* d = out.ptr(y);
    for (int x = box.x; x < box.x + box.width; ++x) d[x] = s[x] ? 255 : 0;
  }
}

cv::Rect grow(const cv::Rect& box, int by, cv::Size limit) {
  return cv::Rect(box.x - by, box.y - by, box.width + 2 * by, box.height + 2 * by) & cv::Rect(cv::Point(), limit);
}

// (Conditions first: the messages are only built for a failure, never per frame.)
void check_mask(const cv::Mat& m, const char* what) {
  if (m.type() != CV_8UC1 || m.dims != 2) throw Error(std::string(what) + ": expected a CV_8UC1 mask");
}

void check_distinct(const cv::Mat& in, const cv::Mat& out, const char* what) {
  if (!in.empty() && in.data == out.data) throw Error(std::string(what) + ": the output must not alias the input");
}

}  // namespace

MaskMode parse_mask_mode(const Params& params, std::string_view key) {
  const std::string mode = params.choice(key, {"background", "object", "hand", "none"}, "background");
  if (mode == "object") return MaskMode::kObject;
  if (mode == "hand") return MaskMode::kHand;
  if (mode == "none") return MaskMode::kNone;
  return MaskMode::kBackground;
}

cv::Mat disk_kernel(int radius) {
  check(radius >= 0, "disk_kernel: negative radius");
  cv::Mat kernel(2 * radius + 1, 2 * radius + 1, CV_8UC1);
  for (int y = 0; y < kernel.rows; ++y) {
    for (int x = 0; x < kernel.cols; ++x) {
      const int dx = x - radius, dy = y - radius;
      kernel.at<std::uint8_t>(y, x) = dx * dx + dy * dy <= radius * radius ? 1 : 0;
    }
  }
  return kernel;
}

cv::Rect nonzero_bounds(const cv::Mat& mask) {
  check_mask(mask, "mask bounds");
  int top = -1, bottom = -1, left = mask.cols, right = -1;
  for (int y = 0; y < mask.rows; ++y) {
    const std::uint8_t* row = mask.ptr(y);
    int x = 0;
    // Empty rows are the common case: skip them 8 bytes at a time.
    for (std::uint64_t word; x + 8 <= mask.cols; x += 8) {
      std::memcpy(&word, row + x, 8);
      if (word) break;
    }
    while (x < mask.cols && !row[x]) ++x;
    if (x == mask.cols) continue;
    if (top < 0) top = y;
    bottom = y;
    left = std::min(left, x);
    int last = mask.cols - 1;
    while (!row[last]) --last;
    right = std::max(right, last);
  }
  if (top < 0) return {};
  return cv::Rect(left, top, right - left + 1, bottom - top + 1);
}

DiskMorphology::DiskMorphology(int radius) : radius_(radius) {
  check(radius >= 0, "disk morphology: negative radius");
  for (int dy = 0; dy <= radius; ++dy) {
    int w = 0;
    while ((w + 1) * (w + 1) + dy * dy <= radius * radius) ++w;
    half_width_.push_back(w);
  }
}

void DiskMorphology::row_distances(const cv::Mat& in, const cv::Rect& r, bool set) {
  constexpr int kFar = 1 << 20;
  for (int y = r.y; y < r.y + r.height; ++y) {
    const std::uint8_t* s = in.ptr(y);
    std::uint8_t* d = distance_.ptr(y);
    int last = -kFar;
    for (int x = r.x; x < r.x + r.width; ++x) {
      if ((s[x] != 0) == set) last = x;
      d[x] = static_cast<std::uint8_t>(std::min(x - last, 255));
    }
    int next = kFar;
    for (int x = r.x + r.width - 1; x >= r.x; --x) {
      if ((s[x] != 0) == set) next = x;
      d[x] = static_cast<std::uint8_t>(std::min<int>(d[x], std::min(next - x, 255)));
    }
  }
}

void DiskMorphology::disk_any(const cv::Rect& sources, const cv::Rect& target, bool invert, cv::Mat& out) {
  const std::uint8_t flip = invert ? 255 : 0;
  for (int y = target.y; y < target.y + target.height; ++y) {
    std::uint8_t* o = out.ptr(y) + target.x;
    std::memset(o, 0, static_cast<std::size_t>(target.width));
    const int lo = std::max(sources.y, y - radius_), hi = std::min(sources.y + sources.height - 1, y + radius_);
    for (int sy = lo; sy <= hi; ++sy) {
      const std::uint8_t h = static_cast<std::uint8_t>(half_width_[static_cast<std::size_t>(std::abs(sy - y))]);
      const std::uint8_t* d = distance_.ptr(sy) + target.x;
      for (int x = 0; x < target.width; ++x) o[x] |= d[x] <= h ? 255 : 0;
    }
    for (int x = 0; x < target.width; ++x) o[x] ^= flip;
  }
}

bool DiskMorphology::prepare(const cv::Mat& in, cv::Mat& out, const char* what, cv::Rect& box) {
  check_mask(in, what);
  check_distinct(in, out, what);
  out.create(in.size(), CV_8UC1);
  distance_.create(in.size(), CV_8UC1);
  fill_mask(out, 0);
  box = nonzero_bounds(in);
  if (box.empty()) return false;
  if (radius_ == 0) {
    binarize_into(in, box, out);
    return false;
  }
  return true;
}

void DiskMorphology::dilate(const cv::Mat& in, cv::Mat& out) {
  cv::Rect box;
  if (!prepare(in, out, "dilation", box)) return;
  const cv::Rect grown = grow(box, radius_, in.size());
  // Outside `box` the mask is clear: its rows are the only sources.
  const cv::Rect sources(grown.x, box.y, grown.width, box.height);
  row_distances(in, sources, true);
  disk_any(sources, grown, false, out);
}

void DiskMorphology::erode(const cv::Mat& in, cv::Mat& out) {
  cv::Rect box;
  if (!prepare(in, out, "erosion", box)) return;
  // A pixel survives when no clear pixel of the image lies within the disk; only `box` can.
  const cv::Rect sources = grow(box, radius_, in.size());
  row_distances(in, sources, false);
  disk_any(sources, box, true, out);
}

void DiskMorphology::open(cv::Mat& mask) {
  erode(mask, temporary_);
  dilate(temporary_, mask);
}

void DiskMorphology::close(cv::Mat& mask) {
  dilate(mask, temporary_);
  erode(temporary_, mask);
}

void fill_mask(cv::Mat& mask, std::uint8_t value) {
  for (int y = 0; y < mask.rows; ++y) std::memset(mask.ptr(y), value, static_cast<std::size_t>(mask.cols) * mask.elemSize());
}

void or_into(cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != CV_8UC1 || b.type() != CV_8UC1) throw Error("mask union: masks of different sizes");
  for (int y = 0; y < a.rows; ++y) {
    std::uint8_t* d = a.ptr(y);
    const std::uint8_t* s = b.ptr(y);
    for (int x = 0; x < a.cols; ++x) d[x] |= s[x];
  }
}

void compose_keep_mask(MaskMode mode, const cv::Mat& hand, const cv::Mat& object, cv::Size size, cv::Mat& keep) {
  keep.create(size, CV_8UC1);
  const auto copy_from = [&](const cv::Mat& from) {
    if (from.size() != size || from.type() != CV_8UC1) throw Error("keep mask: a mask of the wrong size or type");
    for (int y = 0; y < size.height; ++y) std::memcpy(keep.ptr(y), from.ptr(y), static_cast<std::size_t>(size.width));
  };
  switch (mode) {
    case MaskMode::kNone:
      fill_mask(keep, 255);
      return;
    case MaskMode::kHand:
      copy_from(hand);
      return;
    case MaskMode::kObject:
      copy_from(object);
      return;
    case MaskMode::kBackground:
      copy_from(hand);
      or_into(keep, object);
      return;
  }
}

}  // namespace omni::robot
