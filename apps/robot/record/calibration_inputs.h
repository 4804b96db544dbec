// The policy's inputs at steps spread over a replay, written for `omni-convert --precision
// auto|bf16 --calibrate DIR`: as the closed loop feeds them (the ImagePipeline's masked,
// resized views; the state in raw units), so a lower precision is chosen, and its accuracy
// checked, on what the robot sees rather than on random values.
//   DIR/images.npy  uint8    [N, 1, views, 3, H, W]
//   DIR/qpos.npy    float32  [N, 1, state_dim]
// Sample k is the replay's step floor(k * steps / N) (steps over every episode, in order);
// N is at most the number of steps. Written durably when finished (omni/npy.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "policy/policy.h"

namespace omni::robot {

class CalibrationInputs {
 public:
  // `samples` of the replay's `steps` into `dir` (created when finished).
  CalibrationInputs(std::string dir, std::size_t samples, std::size_t steps, const PolicyInfo& info);

  std::size_t samples() const { return samples_; }
  std::size_t taken() const { return taken_; }
  // Takes the policy's inputs of replay step `step` (counted from 0 over all episodes) when
  // it is one of the samples.
  void offer(std::size_t step, std::span<const std::uint8_t> images, std::span<const float> state);
  // Writes the files with the samples taken (fewer than samples() if the replay stopped
  // early; none if none was) and returns their paths.
  std::vector<std::string> finish();

 private:
  std::string dir_;
  std::size_t samples_, steps_, taken_ = 0;
  std::vector<std::int64_t> image_shape_, state_shape_;  // of one sample
  std::vector<std::uint8_t> images_;
  std::vector<float> state_;
};

}  // namespace omni::robot
