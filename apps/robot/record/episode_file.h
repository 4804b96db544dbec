// Episodes in ACT's HDF5 layout (one file per episode, episode_<i>.hdf5), through the HDF5
// C API. The layout, as ACT's record_sim_episodes.py and the PyTorch reference's
// converters/torch/omniadapt/{data,synthetic}.py write it:
//
//   /observations/images/<camera>  uint8 [T, H, W, 3], RGB
//   /observations/qpos             float [T, D]   (float32 from ACT/h5py, float64 from us)
//   /action                        float [T, D_a]
//   attribute sim                  bool (h5py's enum FALSE/TRUE over int8), optional task (str)
//
// ACT also writes /observations/qvel (ignored here). ALOHA's real-robot recorder can store
// each frame JPEG-compressed instead: /observations/images/<camera> uint8 [T, padded bytes]
// (plus /compress_len and attribute compress); the reader decodes those too. The writer's datasets are chunked and
// extendible (a chunk per frame, like ACT's), so frames are appended as they come; flush()
// makes everything written so far readable, close() finishes the file. The file is written as
// PATH.tmp and close() fsyncs and renames it to PATH: an episode that never closed (an error,
// a crash) stays PATH.tmp, readable up to its last flush, and never carries the final name.
//
// Files are untrusted input: the reader validates groups, ranks, dtypes and lengths up front
// and throws omni::Error naming the file and the problem for anything else (not HDF5, a
// truncated file, a different layout, a failed read). Where Debian's HDF5 1.10.8 trusts the
// file (fuzzing found a hang and heap overflows), the structures are walked before HDF5
// decodes them: the root group's and each dataset's object header (hdf5_object_header.h),
// the task string's global heap (hdf5_global_heap.h).
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "omni/error.h"

namespace omni::robot {

struct EpisodeCamera {
  std::string name;  // dataset name under /observations/images
  int height = 0, width = 0;
};

class EpisodeWriter {
 public:
  // Creates (or truncates) `path`. Every camera's frames must have its size; qpos and action
  // rows have `dim` values. `task` (may be empty) is stored as the task attribute.
  EpisodeWriter(const std::string& path, std::vector<EpisodeCamera> cameras, std::size_t dim, bool sim,
                const std::string& task = {});
  ~EpisodeWriter();  // closes without publishing (the file stays PATH.tmp): call close()
  EpisodeWriter(const EpisodeWriter&) = delete;
  EpisodeWriter& operator=(const EpisodeWriter&) = delete;

  // Appends one timestep: one BGR CV_8UC3 frame per camera (in the constructor's order;
  // stored as RGB), qpos and action. Throws omni::Error for a wrong size or a failed write.
  void append(std::span<const cv::Mat> bgr_frames, std::span<const double> qpos, std::span<const double> action);
  // Writes HDF5's buffers and metadata to disk: the file is a valid episode of length() steps.
  void flush();
  void close();

  std::size_t length() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class EpisodeReader {
 public:
  // Opens and validates `path`; throws omni::Error ("<path>: <problem>").
  explicit EpisodeReader(const std::string& path);
  ~EpisodeReader();
  EpisodeReader(EpisodeReader&&) noexcept;
  EpisodeReader& operator=(EpisodeReader&&) noexcept;

  const std::string& path() const;
  std::size_t length() const;      // T
  std::size_t qpos_dim() const;    // D
  std::size_t action_dim() const;  // D_a
  bool sim() const;                // false when the attribute is absent
  const std::string& task() const; // empty when absent
  const std::vector<EpisodeCamera>& cameras() const;  // sorted by name (HDF5's link order)
  // The index of a camera by dataset name; throws omni::Error listing the names if absent.
  std::size_t camera_index(const std::string& name) const;

  // Frame t of camera c into `out` (CV_8UC3 of the camera's size, reallocated only when the
  // size changes): read_rgb gives the stored RGB, read_bgr OpenCV's order.
  void read_rgb(std::size_t camera, std::size_t t, cv::Mat& out);
  void read_bgr(std::size_t camera, std::size_t t, cv::Mat& out);
  // Row t of /observations/qpos (qpos_dim values) or /action (action_dim values), as double.
  void read_qpos(std::size_t t, std::span<double> out);
  void read_action(std::size_t t, std::span<double> out);

 private:
  void decode_frame(std::size_t camera, std::size_t t, cv::Mat& out);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni::robot
