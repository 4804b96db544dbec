// The episode sink of `record`: one ACT-layout HDF5 episode (record/episode_file.h), fed one
// tick at a time, keeping the ticks the motion filter passes (record/motion_filter.h).
//   commanded  (a teleoperator drives the robot) the row is (frames, qpos = q, action = the
//              target commanded at this tick)
//   passive    (a human moves the robot; nothing is commanded) the action of a kept row is
//              the state of the NEXT kept row (what the robot went to), the last row's its own
// With masking, the frames are stored as the policy sees them (the masking section applied,
// background black), so a policy trained on the files matches run and eval.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "camera/frame.h"
#include "record/episode_file.h"
#include "record/motion_filter.h"
#include "vision/image_pipeline.h"

namespace omni::robot {

class EpisodeRecorder {
 public:
  // masking: null to store the raw frames. The file is created at the first kept tick.
  EpisodeRecorder(std::string path, std::vector<std::string> camera_names, std::size_t dof, bool sim, std::string task,
                  MotionEnergyFilter filter, int flush_every, ImagePipeline* masking);

  // One tick: frames (camera order), the measured state, the commanded action (empty: passive).
  void add(std::span<const Frame> frames, std::span<const double> q, std::span<const double> action);
  // Writes the pending passive row and closes the file; the rows written (0: no file).
  std::size_t close();

  std::uint64_t ticks() const { return ticks_; }
  std::uint64_t kept() const { return kept_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> camera_names_;
  std::size_t dof_;
  bool sim_;
  std::string task_;
  MotionEnergyFilter filter_;
  int flush_every_;
  ImagePipeline* masking_;
  std::unique_ptr<EpisodeWriter> writer_;
  std::vector<cv::Mat> images_, pending_images_;
  std::vector<std::uint8_t> packed_scratch_;
  std::vector<double> pending_q_;
  bool has_pending_ = false;
  std::uint64_t ticks_ = 0, kept_ = 0;
};

}  // namespace omni::robot
