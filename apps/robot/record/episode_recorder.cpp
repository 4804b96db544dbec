#include "record/episode_recorder.h"

#include <algorithm>

namespace omni::robot {

EpisodeRecorder::EpisodeRecorder(std::string path, std::vector<std::string> camera_names, std::size_t dof, bool sim,
                                 std::string task, MotionEnergyFilter filter, int flush_every, ImagePipeline* masking)
    : path_(std::move(path)),
      camera_names_(std::move(camera_names)),
      dof_(dof),
      sim_(sim),
      task_(std::move(task)),
      filter_(std::move(filter)),
      flush_every_(flush_every),
      masking_(masking),
      images_(camera_names_.size()),
      pending_images_(camera_names_.size()),
      packed_scratch_(3 * camera_names_.size()),
      pending_q_(dof, 0.0) {
  filter_.reset();
  if (masking_) masking_->reset();  // a new scene: segment the first frame again
}

void EpisodeRecorder::add(std::span<const Frame> frames, std::span<const double> q, std::span<const double> action) {
  ++ticks_;
  // The masks track every frame, kept or not.
  if (masking_) masking_->process(frames, packed_scratch_);
  if (!filter_.keep(q)) return;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    if (masking_) {
      images_[c].create(frames[c].bgr.size(), CV_8UC3);
      images_[c].setTo(cv::Scalar::all(0));
      frames[c].bgr.copyTo(images_[c], masking_->mask(c));
    } else {
      images_[c] = frames[c].bgr;  // a header: the row is written before the next grab
    }
  }
  if (!writer_) {
    std::vector<EpisodeCamera> layout;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      layout.push_back({camera_names_[c], frames[c].bgr.rows, frames[c].bgr.cols});
    }
    writer_ = std::make_unique<EpisodeWriter>(path_, std::move(layout), dof_, sim_, task_);
  }
  if (!action.empty()) {
    writer_->append(images_, q, action);
  } else {
    if (has_pending_) writer_->append(pending_images_, pending_q_, q);
    for (std::size_t c = 0; c < frames.size(); ++c) images_[c].copyTo(pending_images_[c]);
    std::copy(q.begin(), q.end(), pending_q_.begin());
    has_pending_ = true;
  }
  ++kept_;
  if (kept_ % static_cast<std::uint64_t>(flush_every_) == 0) writer_->flush();
}

std::size_t EpisodeRecorder::close() {
  if (!writer_) return 0;
  if (has_pending_) writer_->append(pending_images_, pending_q_, pending_q_);  // the last row holds
  has_pending_ = false;
  const std::size_t rows = writer_->length();
  writer_->close();
  writer_.reset();
  return rows;
}

}  // namespace omni::robot
