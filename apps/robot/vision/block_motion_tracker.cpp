// "flow" (the default): block-matching motion from the current grey frame back to the
// previous one; remapping the previous masks through it moves them onto the current frame,
// a morphological open + close (our disks) removes the specks and holes the warp leaves.
// Allocation-free after the first frame of a size (OpenCV's Farneback is not: kind
// "farneback").
//
// The motion is only needed where a mask can land: the masks' bounding box grown by
// margin_px, averaged down by an integer factor to at most max_flow_pixels. On that grey
// image, every block_px x block_px block of the current frame looks for its best match (sum
// of absolute differences, plus a small penalty per pixel of motion so that flat, ambiguous
// blocks stay still) in the previous frame: first on a half-resolution level within
// search_px, then refined by +-2 px at full resolution. The per-block vectors, bilinearly
// interpolated between block centres, give every pixel of the box where it was before.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "vision/mask_ops.h"
#include "vision/tracker.h"

namespace omni::robot {

namespace {

// A grey image window: rows of `width` bytes, `step` apart.
struct Grey {
  std::uint8_t* data = nullptr;
  std::size_t step = 0;
  int width = 0, height = 0;
  std::uint8_t* row(int y) const { return data + static_cast<std::size_t>(y) * step; }
};

Grey window(cv::Mat& m, const cv::Rect& r) {
  return Grey{m.ptr(r.y) + r.x, m.step[0], r.width, r.height};
}

// OpenCV's BGR -> grey weights (Rec. 601), in 14-bit fixed point.
void to_grey(const cv::Mat& bgr, cv::Mat& grey) {
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* s = bgr.ptr(y);
    std::uint8_t* d = grey.ptr(y);
    for (int x = 0; x < bgr.cols; ++x, s += 3) d[x] = static_cast<std::uint8_t>((s[0] * 1868 + s[1] * 9617 + s[2] * 4899 + 8192) >> 14);
  }
}

// out = in averaged over factor x factor blocks (out's size: in's / factor, rounded down).
void average_down(const Grey& in, int factor, const Grey& out) {
  const int area = factor * factor;
  for (int y = 0; y < out.height; ++y) {
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < out.width; ++x) {
      int sum = 0;
      for (int dy = 0; dy < factor; ++dy) {
        const std::uint8_t* s = in.row(y * factor + dy) + x * factor;
        for (int dx = 0; dx < factor; ++dx) sum += s[dx];
      }
      d[x] = static_cast<std::uint8_t>((sum + area / 2) / area);
    }
  }
}

// Sum of absolute differences of the size x size window of `a` at (ax, ay) and of `b` at
// (bx, by); both windows lie inside their images.
int sad(const Grey& a, int ax, int ay, const Grey& b, int bx, int by, int size) {
  int sum = 0;
  for (int y = 0; y < size; ++y) {
    const std::uint8_t* p = a.row(ay + y) + ax;
    const std::uint8_t* q = b.row(by + y) + bx;
    for (int x = 0; x < size; ++x) sum += std::abs(p[x] - q[x]);
  }
  return sum;
}

struct Motion {
  int dx = 0, dy = 0;
};

constexpr int kRefineRadius = 2;

// The best displacement of current's window at (x, y) into previous, within `radius` of
// `guess`, the window kept inside both images. `costs`, when given, receives the cost of
// every candidate ((2 radius + 1)^2, row-major; INT_MAX where the window left the image).
Motion best_match(const Grey& current, const Grey& previous, int x, int y, int size, Motion guess, int radius,
                  int penalty, int* costs = nullptr) {
  Motion best = guess;
  int best_cost = std::numeric_limits<int>::max();
  for (int dy = guess.dy - radius; dy <= guess.dy + radius; ++dy) {
    for (int dx = guess.dx - radius; dx <= guess.dx + radius; ++dx) {
      int cost = std::numeric_limits<int>::max();
      if (y + dy >= 0 && y + dy + size <= previous.height && x + dx >= 0 && x + dx + size <= previous.width) {
        cost = sad(current, x, y, previous, x + dx, y + dy, size) + penalty * (std::abs(dx) + std::abs(dy));
        if (cost < best_cost) {
          best_cost = cost;
          best = {dx, dy};
        }
      }
      if (costs) *costs++ = cost;
    }
  }
  return best;
}

// The sub-pixel offset (-0.5..0.5) of a cost minimum from its neighbours (a parabola's vertex).
float vertex(int before, int at, int after) {
  if (before == std::numeric_limits<int>::max() || after == std::numeric_limits<int>::max()) return 0.0f;
  const double curvature = static_cast<double>(before) - 2.0 * at + after;
  if (curvature <= 0) return 0.0f;
  return static_cast<float>(std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5));
}

// Per output pixel of an axis: the two block centres around it and the second's weight.
struct Interpolation {
  std::vector<int> lower;
  std::vector<float> upper_weight;
};

class BlockMotionTracker final : public Tracker {
 public:
  explicit BlockMotionTracker(const Params& params)
      : open_(radius(params, "open_px", 2)), close_(radius(params, "close_px", 2)) {
    margin_ = static_cast<int>(params.integer("margin_px", 32));
    if (margin_ < 0 || margin_ > 1000) params.fail("margin_px", "must lie in 0..1000");
    const std::int64_t max_pixels = params.integer("max_flow_pixels", 40000);
    if (max_pixels < 1024 || max_pixels > 100000000) params.fail("max_flow_pixels", "must lie in 1024..1e8");
    max_pixels_ = static_cast<double>(max_pixels);
    block_ = static_cast<int>(params.integer("block_px", 8));
    if (block_ < 4 || block_ > 32 || block_ % 2 != 0) params.fail("block_px", "must be an even number in 4..32");
    search_ = static_cast<int>(params.integer("search_px", 8));
    if (search_ < 1 || search_ > 64) params.fail("search_px", "must lie in 1..64");
    penalty_ = static_cast<int>(params.integer("motion_penalty", 2));
    if (penalty_ < 0 || penalty_ > 1000) params.fail("motion_penalty", "must lie in 0..1000");
  }

  void reset(const cv::Mat& bgr) override {
    allocate(bgr.size());
    to_grey(bgr, previous_);
    soft_valid_ = 0;  // fresh masks: the soft ones start from them again
  }

  void track(const cv::Mat& bgr, std::span<cv::Mat> masks) override {
    if (previous_.size() != bgr.size()) {  // no reference frame yet, or the source changed size
      reset(bgr);
      return;
    }
    to_grey(bgr, current_);
    cv::Rect box;
    for (const cv::Mat& mask : masks) box |= nonzero_bounds(mask);
    if (!box.empty()) {
      box = cv::Rect(box.x - margin_, box.y - margin_, box.width + 2 * margin_, box.height + 2 * margin_) &
            cv::Rect(0, 0, bgr.cols, bgr.rows);
      estimate_motion(box);
      choose_vectors(box);
      // The soft masks follow the masks from their last reset (warm-up: their count).
      if (soft_.size() < masks.size()) soft_.resize(masks.size());
      for (std::size_t k = 0; k < masks.size(); ++k) {
        if (soft_valid_ <= k || soft_[k].size() != masks[k].size()) {
          soft_[k].create(masks[k].size(), CV_8UC1);
          masks[k].copyTo(soft_[k]);
        }
        warp(box, soft_[k], masks[k]);
      }
      soft_valid_ = std::max(soft_valid_, masks.size());
    }
    std::swap(previous_, current_);
  }

 private:
  static int radius(const Params& params, const char* key, std::int64_t fallback) {
    const std::int64_t r = params.integer(key, fallback);
    if (r < 0 || r > 30) params.fail(key, "must lie in 0..30");
    return static_cast<int>(r);
  }

  void allocate(cv::Size size) {
    if (previous_.size() == size) return;
    previous_.create(size, CV_8UC1);
    current_.create(size, CV_8UC1);
    for (cv::Mat* m : {&small_previous_, &small_current_, &half_previous_, &half_current_, &warped_}) m->create(size, CV_8UC1);
    field_.create(size, CV_32FC2);
    const std::size_t blocks = static_cast<std::size_t>(size.width / 4 + 2) * static_cast<std::size_t>(size.height / 4 + 2);
    dx_.assign(blocks, 0.0f);
    dy_.assign(blocks, 0.0f);
    columns_.lower.assign(static_cast<std::size_t>(size.width), 0);
    columns_.upper_weight.assign(static_cast<std::size_t>(size.width), 0.0f);
    rows_.lower.assign(static_cast<std::size_t>(size.height), 0);
    rows_.upper_weight.assign(static_cast<std::size_t>(size.height), 0.0f);
  }

  // Per block of the box's small image: where it was in the previous frame (full pixels).
  void estimate_motion(const cv::Rect& box) {
    factor_ = std::max(1, static_cast<int>(std::ceil(std::sqrt(box.area() / max_pixels_))));
    const Grey full_previous = window(previous_, box), full_current = window(current_, box);
    Grey previous = full_previous, current = full_current;
    if (factor_ > 1) {
      const cv::Rect small(0, 0, box.width / factor_, box.height / factor_);
      previous = window(small_previous_, small);
      current = window(small_current_, small);
      average_down(full_previous, factor_, previous);
      average_down(full_current, factor_, current);
    }
    const cv::Rect half(0, 0, previous.width / 2, previous.height / 2);
    const Grey half_previous = window(half_previous_, half), half_current = window(half_current_, half);
    average_down(previous, 2, half_previous);
    average_down(current, 2, half_current);

    blocks_x_ = std::max(1, previous.width / block_);
    blocks_y_ = std::max(1, previous.height / block_);
    const int size = std::min({block_, previous.width, previous.height});
    const int half_size = std::min({block_, half.width, half.height});
    const int coarse_radius = (search_ + 1) / 2;
    for (int j = 0; j < blocks_y_; ++j) {
      for (int i = 0; i < blocks_x_; ++i) {
        // The block's window, and a window of the same size around its centre at half resolution.
        const int x = std::min(i * block_, previous.width - size), y = std::min(j * block_, previous.height - size);
        Motion m;
        if (half_size >= 4) {
          const int hx = std::clamp((x + size / 2) / 2 - half_size / 2, 0, half.width - half_size);
          const int hy = std::clamp((y + size / 2) / 2 - half_size / 2, 0, half.height - half_size);
          m = best_match(half_current, half_previous, hx, hy, half_size, {}, coarse_radius, penalty_);
          m = {2 * m.dx, 2 * m.dy};
        }
        int costs[(2 * kRefineRadius + 1) * (2 * kRefineRadius + 1)];
        const Motion guess = m;
        m = best_match(current, previous, x, y, size, guess, kRefineRadius, penalty_, costs);
        // Sub-pixel: integer steps would round every frame's motion the same way and drift.
        const int side = 2 * kRefineRadius + 1;
        const int cx = m.dx - guess.dx + kRefineRadius, cy = m.dy - guess.dy + kRefineRadius;
        const auto cost = [&](int px, int py) {
          return px < 0 || py < 0 || px >= side || py >= side ? std::numeric_limits<int>::max() : costs[py * side + px];
        };
        const float fx = vertex(cost(cx - 1, cy), cost(cx, cy), cost(cx + 1, cy));
        const float fy = vertex(cost(cx, cy - 1), cost(cx, cy), cost(cx, cy + 1));
        const std::size_t b = static_cast<std::size_t>(j * blocks_x_ + i);
        dx_[b] = (static_cast<float>(m.dx) + fx) * static_cast<float>(factor_);
        dy_[b] = (static_cast<float>(m.dy) + fy) * static_cast<float>(factor_);
      }
    }
    interpolation(columns_, box.width, blocks_x_);
    interpolation(rows_, box.height, blocks_y_);
  }

  // Full-resolution pixel p of an axis (0..n-1 inside the box) between block centres.
  void interpolation(Interpolation& axis, int n, int blocks) const {
    const float block_full = static_cast<float>(block_ * factor_);
    for (int p = 0; p < n; ++p) {
      const float at = std::clamp((p + 0.5f) / block_full - 0.5f, 0.0f, static_cast<float>(blocks - 1));
      const int lower = std::min(static_cast<int>(at), std::max(0, blocks - 2));
      axis.lower[static_cast<std::size_t>(p)] = lower;
      axis.upper_weight[static_cast<std::size_t>(p)] = blocks > 1 ? at - static_cast<float>(lower) : 0.0f;
    }
  }

  // 3x3 sum of absolute differences between the current frame at (x, y) and the previous
  // one at (x + dx, y + dy) (clamped to the image): how well a vector explains a pixel.
  int pixel_cost(int x, int y, int dx, int dy) const {
    int sum = 0;
    for (int oy = -1; oy <= 1; ++oy) {
      const int cy = std::clamp(y + oy, 0, current_.rows - 1), py = std::clamp(y + oy + dy, 0, previous_.rows - 1);
      const std::uint8_t* c = current_.ptr(cy);
      const std::uint8_t* p = previous_.ptr(py);
      for (int ox = -1; ox <= 1; ++ox) {
        sum += std::abs(c[std::clamp(x + ox, 0, current_.cols - 1)] - p[std::clamp(x + ox + dx, 0, previous_.cols - 1)]);
      }
    }
    return sum;
  }

  // Per box pixel: the vector of one of the four blocks around it, the one that explains the
  // pixel's neighbourhood best (ties: the nearest block). Interpolating the vectors instead
  // would smear a moving hand's edge into the still background next to it.
  void choose_vectors(const cv::Rect& box) {
    const std::size_t next_x = blocks_x_ > 1 ? 1 : 0;
    const std::size_t next_y = blocks_y_ > 1 ? static_cast<std::size_t>(blocks_x_) : 0;
    for (int y = 0; y < box.height; ++y) {
      const std::size_t row_block = static_cast<std::size_t>(rows_.lower[static_cast<std::size_t>(y)] * blocks_x_);
      const float wy = rows_.upper_weight[static_cast<std::size_t>(y)];
      cv::Vec2f* out = field_.ptr<cv::Vec2f>(box.y + y) + box.x;
      for (int x = 0; x < box.width; ++x) {
        const std::size_t b = row_block + static_cast<std::size_t>(columns_.lower[static_cast<std::size_t>(x)]);
        const float wx = columns_.upper_weight[static_cast<std::size_t>(x)];
        const std::size_t candidates[4] = {b, b + next_x, b + next_y, b + next_y + next_x};
        const float weights[4] = {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy};
        std::size_t best = 0;
        for (std::size_t k = 1; k < 4; ++k) best = weights[k] > weights[best] ? k : best;
        const std::size_t nearest = candidates[best];
        bool uniform = true;
        for (std::size_t c : candidates) uniform = uniform && dx_[c] == dx_[nearest] && dy_[c] == dy_[nearest];
        if (!uniform) {
          const int px = box.x + x, py = box.y + y;
          int best_cost = pixel_cost(px, py, static_cast<int>(std::lround(dx_[nearest])), static_cast<int>(std::lround(dy_[nearest])));
          for (std::size_t k = 0; k < 4; ++k) {
            const std::size_t c = candidates[k];
            if (c == candidates[best]) continue;
            const int cost = pixel_cost(px, py, static_cast<int>(std::lround(dx_[c])), static_cast<int>(std::lround(dy_[c])));
            if (cost < best_cost) {
              best_cost = cost;
              best = k;
            }
          }
        }
        out[x] = cv::Vec2f(dx_[candidates[best]], dy_[candidates[best]]);
      }
    }
  }

  // The soft mask moved by the field (bilinear, zero outside the box: no mask can land there),
  // the mask its half threshold, cleaned up. The soft mask keeps the sub-pixel position a
  // thresholded one would round away every frame; a contrast stretch keeps its edge sharp.
  void warp(const cv::Rect& box, cv::Mat& soft, cv::Mat& mask) {
    for (int y = 0; y < mask.rows; ++y) std::memset(warped_.ptr(y), 0, static_cast<std::size_t>(mask.cols));
    for (int y = 0; y < box.height; ++y) {
      const cv::Vec2f* vectors = field_.ptr<cv::Vec2f>(box.y + y) + box.x;
      std::uint8_t* out = warped_.ptr(box.y + y) + box.x;
      for (int x = 0; x < box.width; ++x) {
        const float v = sample(soft, static_cast<float>(box.x + x) + vectors[x][0], static_cast<float>(box.y + y) + vectors[x][1]);
        out[x] = static_cast<std::uint8_t>(std::clamp(128.0f + 1.5f * (v - 128.0f) + 0.5f, 0.0f, 255.0f));
      }
    }
    for (int y = 0; y < mask.rows; ++y) {
      std::memcpy(soft.ptr(y), warped_.ptr(y), static_cast<std::size_t>(mask.cols));
      const std::uint8_t* s = soft.ptr(y);
      std::uint8_t* m = mask.ptr(y);
      for (int x = 0; x < mask.cols; ++x) m[x] = s[x] >= 128 ? 255 : 0;
    }
    if (open_.radius() > 0) open_.open(mask);
    if (close_.radius() > 0) close_.close(mask);
  }

  // Bilinear sample of a mask, 0 outside.
  static float sample(const cv::Mat& mask, float x, float y) {
    const float fx = std::floor(x), fy = std::floor(y);
    const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
    const float ax = x - fx, ay = y - fy;
    const auto at = [&](int px, int py) -> float {
      return px < 0 || py < 0 || px >= mask.cols || py >= mask.rows ? 0.0f : mask.ptr(py)[px];
    };
    const float top = at(x0, y0) + ax * (at(x0 + 1, y0) - at(x0, y0));
    const float bottom = at(x0, y0 + 1) + ax * (at(x0 + 1, y0 + 1) - at(x0, y0 + 1));
    return top + ay * (bottom - top);
  }

  int margin_ = 32, block_ = 8, search_ = 8, penalty_ = 2;
  double max_pixels_ = 40000;
  DiskMorphology open_, close_;
  cv::Mat previous_, current_;                      // grey frames, full resolution
  cv::Mat small_previous_, small_current_;          // the box averaged down (windows at the top left)
  cv::Mat half_previous_, half_current_;            // and at half that resolution
  cv::Mat warped_;
  cv::Mat field_;                                   // CV_32FC2: per pixel of the box, where it was
  std::vector<cv::Mat> soft_;                       // per mask: 0..255, its edge at 128
  std::size_t soft_valid_ = 0;                      // soft_[k] follows masks[k] for k below this
  int factor_ = 1, blocks_x_ = 1, blocks_y_ = 1;  // of the last estimate
  std::vector<float> dx_, dy_;  // per block, full-resolution pixels
  Interpolation columns_, rows_;
};

const TrackerRegistry::Registration registration{
    "flow", [](const Params& params) -> std::unique_ptr<Tracker> { return std::make_unique<BlockMotionTracker>(params); }};

}  // namespace

}  // namespace omni::robot
