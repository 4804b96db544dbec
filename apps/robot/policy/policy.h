// The OminiAdapt policy through the runtime's public API: one omni::Session, the model
// metadata the app needs, and the inputs/outputs as spans into the session's arena (write
// the images and state in place, run, read the action chunk; nothing is copied).
//
//   policy:                      # the config section this reads
//     model: policy.omni
//     task: pick                 # one of the model's task_names (DABN); --task overrides
//     dabn: freeze               # freeze | adapt
//     threads: 2
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/params.h"

namespace omni::robot {

// What the model file's metadata says about its inputs and outputs.
struct PolicyInfo {
  std::vector<std::string> camera_names;  // the view order of the image input
  int image_height = 0, image_width = 0;
  int state_dim = 0, action_dim = 0, chunk_size = 0;
  std::vector<std::string> task_names;
  int attention_height = 0, attention_width = 0;  // 0 when the model has no spatial_attention output
};

class Policy {
 public:
  Policy(const Params& policy, const std::string& config_dir);
  ~Policy();
  Policy(Policy&&) noexcept;
  Policy& operator=(Policy&&) noexcept;

  const PolicyInfo& info() const;
  // Selects one of info().task_names for the DABN layers (the task interpreter's choice);
  // throws omni::Error for a name the model does not have.
  void set_task(const std::string& task);

  std::span<std::uint8_t> images();  // [N, 3, H, W] uint8 RGB, the session's input
  std::span<float> state();          // [state_dim], raw units (the graph normalizes)
  void run();                        // no heap allocation after the first run
  // A new episode or trial: DABN statistics back to the trained ones (adapt mode moves them).
  void reset();
  std::span<const float> actions() const;            // [chunk_size, action_dim], raw units
  std::span<const float> spatial_attention() const;  // [N, h, w] in [0, 1], or empty

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni::robot
