#include "record/calibration_inputs.h"

#include <algorithm>
#include <filesystem>

#include "omni/error.h"
#include "omni/npy.h"

namespace omni::robot {

CalibrationInputs::CalibrationInputs(std::string dir, std::size_t samples, std::size_t steps, const PolicyInfo& info)
    : dir_(std::move(dir)),
      samples_(std::min(samples, steps)),
      steps_(steps),
      image_shape_{1, static_cast<std::int64_t>(info.camera_names.size()), 3, info.image_height, info.image_width},
      state_shape_{1, info.state_dim} {
  std::size_t image_bytes = 1, state_values = 1;
  for (std::int64_t d : image_shape_) image_bytes *= static_cast<std::size_t>(d);
  for (std::int64_t d : state_shape_) state_values *= static_cast<std::size_t>(d);
  images_.reserve(samples_ * image_bytes);
  state_.reserve(samples_ * state_values);
}

void CalibrationInputs::offer(std::size_t step, std::span<const std::uint8_t> images, std::span<const float> state) {
  if (taken_ >= samples_ || step != taken_ * steps_ / samples_) return;
  images_.insert(images_.end(), images.begin(), images.end());
  state_.insert(state_.end(), state.begin(), state.end());
  ++taken_;
}

std::vector<std::string> CalibrationInputs::finish() {
  if (taken_ == 0) return {};
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  check(!ec, dir_ + ": cannot create the calibration folder (" + ec.message() + ")");
  auto stacked = [&](const std::vector<std::int64_t>& one) {
    std::vector<std::int64_t> shape = {static_cast<std::int64_t>(taken_)};
    shape.insert(shape.end(), one.begin(), one.end());
    return shape;
  };
  const std::string images = (std::filesystem::path(dir_) / "images.npy").string();
  const std::string qpos = (std::filesystem::path(dir_) / "qpos.npy").string();
  write_npy(images, DType::kUInt8, stacked(image_shape_), images_.data());
  write_npy(qpos, DType::kFloat32, stacked(state_shape_), state_.data());
  return {images, qpos};
}

}  // namespace omni::robot
