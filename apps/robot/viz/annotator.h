// The pictures of a run: an annotated video (every view with its mask overlay and the CBAM
// spatial-attention heat-map, the predicted action chunk plotted over time; the first frame
// also carries a caption: the task interpretation), PNG snapshots, and a latency histogram
// at exit. Drawing happens off the control loop (the loop hands
// copies to a low-priority thread), so nothing here is on a deadline.
//
//   outputs:                       # the config section this reads
//     dir: runs/latest             # --output-dir overrides
//     video: true                  # annotated.avi (MJPG)
//     snapshot_every: 30           # a PNG every N policy ticks (0: none)
#pragma once

#include <opencv2/core.hpp>

#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/clock.h"
#include "core/params.h"

namespace omni::robot {

struct AnnotatedTick {
  std::vector<cv::Mat> views;      // BGR frames, model view order
  std::vector<cv::Mat> masks;      // CV_8UC1 0/255 per view (may be empty: no masking)
  std::vector<float> attention;    // [views, h, w] in [0, 1], or empty
  int attention_height = 0, attention_width = 0;
  std::vector<float> chunk;        // [chunk_size, action_dim], the policy's raw prediction
  std::vector<double> command;     // the command sent at this tick (after smoothing/limits)
  Nanos stamp = 0;
  std::uint64_t tick = 0;
};

class Annotator {
 public:
  Annotator(const Params& outputs, const std::string& output_dir, std::vector<std::string> view_names,
            int chunk_size, int action_dim);
  ~Annotator();  // finishes the video
  // Text lines drawn over the first frame added (the task interpretation; too long a line is
  // cut to the frame's width).
  void set_first_frame_caption(std::vector<std::string> lines);
  void add(const AnnotatedTick& tick);
  // Closes the video; the paths written so far (video first, then snapshots).
  std::vector<std::string> finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A PNG with one histogram per named latency series (milliseconds).
void write_latency_histogram(const std::string& png_path,
                             const std::vector<std::pair<std::string, std::vector<double>>>& series_ms);

}  // namespace omni::robot
