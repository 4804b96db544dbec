// One view into the policy's image input in one pass: mask (background -> black), resize to
// the model's H x W, BGR -> RGB, HWC -> CHW, uint8, written straight into the input tensor.
// Downscaling averages areas (what cv::resize's INTER_AREA computes: each output pixel is
// the mean of the source rectangle it covers, fractional edge pixels weighted), upscaling
// is bilinear (pixel centres aligned), separably per axis. The sampling tables are built at
// the first frame of a size; no allocation after that.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace omni::robot {

class ImagePacker {
 public:
  ImagePacker(int height, int width);

  // `bgr` CV_8UC3 of any size; `keep` CV_8UC1 of the frame's size (nonzero = keep) or empty
  // (keep everything); `out` exactly 3 * height * width bytes: the R, G, B planes.
  void pack(const cv::Mat& bgr, const cv::Mat& keep, std::span<std::uint8_t> out);

 private:
  // One axis' resampling: output i = sum over its taps of weight * source[index].
  struct Axis {
    std::vector<int> first;    // per output: its first tap; first[n] = the number of taps
    std::vector<int> index;    // per tap: the source pixel
    std::vector<float> weight;
    void build(int source, int target);
  };
  void prepare(cv::Size frame);
  // Whole-number factors on both axes (640x480 -> 320x240): plain block means, in integers.
  void pack_blocks(const cv::Mat& bgr, const cv::Mat& keep, std::uint8_t* const planes[3]);
  // The source row `y`, masked and resampled along x, into a cache slot: 3 * width floats.
  const float* resampled_row(const cv::Mat& bgr, const cv::Mat& keep, int y);

  int height_, width_;
  cv::Size prepared_;
  Axis rows_, columns_;
  std::vector<float> cache_[2];  // two resampled source rows (neighbouring output rows share rows)
  int cached_row_[2] = {-1, -1};
  int next_slot_ = 0;
  std::vector<float> sum_;  // the output row being accumulated, 3 * width
  std::vector<std::uint32_t> block_sums_;  // the same for pack_blocks
};

}  // namespace omni::robot
