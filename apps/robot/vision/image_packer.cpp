#include "vision/image_packer.h"

#include <algorithm>
#include <cmath>

#include "omni/error.h"

namespace omni::robot {

ImagePacker::ImagePacker(int height, int width) : height_(height), width_(width) {
  check(height > 0 && width > 0, "image packing: the model's image size must be positive");
  for (std::vector<float>& row : cache_) row.resize(3 * static_cast<std::size_t>(width));
  sum_.resize(3 * static_cast<std::size_t>(width));
  block_sums_.resize(3 * static_cast<std::size_t>(width));
}

void ImagePacker::Axis::build(int source, int target) {
  first.clear();
  index.clear();
  weight.clear();
  const double scale = static_cast<double>(source) / target;
  for (int i = 0; i < target; ++i) {
    first.push_back(static_cast<int>(index.size()));
    if (scale >= 1.0) {
      // Area: the source interval [i * scale, (i + 1) * scale), each pixel by its overlap.
      const double begin = i * scale, end = std::min<double>(source, (i + 1) * scale);
      for (int s = static_cast<int>(std::floor(begin)); s < end; ++s) {
        const double overlap = std::min<double>(s + 1, end) - std::max<double>(s, begin);
        if (overlap <= 1e-9) continue;
        index.push_back(s);
        weight.push_back(static_cast<float>(overlap / scale));
      }
    } else {
      // Bilinear between the two nearest source centres, clamped at the edges.
      const double at = std::clamp((i + 0.5) * scale - 0.5, 0.0, source - 1.0);
      const int s = std::min(static_cast<int>(at), source - 1);
      const double f = at - s;
      index.push_back(s);
      weight.push_back(static_cast<float>(1.0 - f));
      if (f > 0) {
        index.push_back(s + 1);
        weight.push_back(static_cast<float>(f));
      }
    }
  }
  first.push_back(static_cast<int>(index.size()));
}

void ImagePacker::prepare(cv::Size frame) {
  if (prepared_ == frame) return;
  rows_.build(frame.height, height_);
  columns_.build(frame.width, width_);
  prepared_ = frame;
  cached_row_[0] = cached_row_[1] = -1;
}

const float* ImagePacker::resampled_row(const cv::Mat& bgr, const cv::Mat& keep, int y) {
  for (int slot = 0; slot < 2; ++slot) {
    if (cached_row_[slot] == y) return cache_[slot].data();
  }
  const int slot = next_slot_;
  next_slot_ = 1 - next_slot_;
  cached_row_[slot] = y;
  float* out = cache_[slot].data();
  const std::uint8_t* pixels = bgr.ptr(y);
  const std::uint8_t* kept = keep.empty() ? nullptr : keep.ptr(y);
  const int* first = columns_.first.data();
  const int* index = columns_.index.data();
  const float* weight = columns_.weight.data();
  for (int x = 0; x < width_; ++x) {
    float b = 0, g = 0, r = 0;
    for (int t = first[x]; t < first[x + 1]; ++t) {
      const int s = index[t];
      const float w = kept && !kept[s] ? 0.0f : weight[t];  // the background counts as black
      const std::uint8_t* p = pixels + 3 * s;
      b += w * p[0];
      g += w * p[1];
      r += w * p[2];
    }
    out[3 * x] = b;
    out[3 * x + 1] = g;
    out[3 * x + 2] = r;
  }
  return out;
}

void ImagePacker::pack_blocks(const cv::Mat& bgr, const cv::Mat& keep, std::uint8_t* const planes[3]) {
  const int kx = bgr.cols / width_, ky = bgr.rows / height_;
  const std::uint32_t area = static_cast<std::uint32_t>(kx * ky);
  const float inverse = 1.0f / static_cast<float>(area);
  std::uint32_t* sums = block_sums_.data();
  for (int y = 0; y < height_; ++y) {
    std::fill(block_sums_.begin(), block_sums_.end(), 0u);
    for (int sy = y * ky; sy < (y + 1) * ky; ++sy) {
      const std::uint8_t* p = bgr.ptr(sy);
      const std::uint8_t* kept = keep.empty() ? nullptr : keep.ptr(sy);
      if (kx == 2 && !kept) {  // the common 2:1 case, unmasked
        for (int x = 0; x < width_; ++x, p += 6) {
          sums[3 * x] += static_cast<std::uint32_t>(p[0] + p[3]);
          sums[3 * x + 1] += static_cast<std::uint32_t>(p[1] + p[4]);
          sums[3 * x + 2] += static_cast<std::uint32_t>(p[2] + p[5]);
        }
        continue;
      }
      for (int x = 0; x < width_; ++x) {
        for (int sx = 0; sx < kx; ++sx, p += 3) {
          const std::uint32_t k = kept ? (*kept++ != 0) : 1;  // the background counts as black
          sums[3 * x] += k * p[0];
          sums[3 * x + 1] += k * p[1];
          sums[3 * x + 2] += k * p[2];
        }
      }
    }
    // The rounded mean (half up, as the tables' path); the quarter keeps float rounding off exact means.
    const std::size_t base = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
    for (int c = 0; c < 3; ++c) {
      std::uint8_t* out = planes[c] + base;
      for (int x = 0; x < width_; ++x) {
        out[x] = static_cast<std::uint8_t>((static_cast<float>(sums[3 * x + c] + area / 2) + 0.25f) * inverse);
      }
    }
  }
}

void ImagePacker::pack(const cv::Mat& bgr, const cv::Mat& keep, std::span<std::uint8_t> out) {
  const std::size_t plane = static_cast<std::size_t>(height_) * static_cast<std::size_t>(width_);
  if (out.size() != 3 * plane) throw Error("image packing: the output has " + std::to_string(out.size()) + " bytes, not 3 x " +
                                           std::to_string(height_) + " x " + std::to_string(width_));
  if (bgr.type() != CV_8UC3 || bgr.empty() || bgr.dims != 2) {
    throw Error("image packing: the frame is not a non-empty 8-bit BGR image");
  }
  if (!keep.empty() && (keep.size() != bgr.size() || keep.type() != CV_8UC1)) {
    throw Error("image packing: the mask does not match the frame");
  }
  std::uint8_t* planes[3] = {out.data() + 2 * plane, out.data() + plane, out.data()};  // B, G, R
  if (bgr.cols % width_ == 0 && bgr.rows % height_ == 0) return pack_blocks(bgr, keep, planes);
  prepare(bgr.size());
  // The frame's rows change from call to call: the cache holds rows of this frame only.
  cached_row_[0] = cached_row_[1] = -1;
  const int* first = rows_.first.data();
  float* sum = sum_.data();
  const std::size_t row_floats = 3 * static_cast<std::size_t>(width_);
  for (int y = 0; y < height_; ++y) {
    std::fill(sum, sum + row_floats, 0.0f);
    for (int t = first[y]; t < first[y + 1]; ++t) {
      const float w = rows_.weight[static_cast<std::size_t>(t)];
      const float* row = resampled_row(bgr, keep, rows_.index[static_cast<std::size_t>(t)]);
      for (std::size_t i = 0; i < row_floats; ++i) sum[i] += w * row[i];
    }
    const std::size_t base = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
    for (int x = 0; x < width_; ++x) {
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(sum[3 * x + c] + 0.5f, 0.0f, 255.0f);
        planes[c][base + static_cast<std::size_t>(x)] = static_cast<std::uint8_t>(v);
      }
    }
  }
}

}  // namespace omni::robot
