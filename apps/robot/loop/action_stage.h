// The middle stage of the control loop: what turns the newest observation (one frame per
// view and the robot state at that moment) into a chunk of position targets. The policy is
// one (policy/policy_stage.h: mask, pack, infer); the scripted teleoperator of the simulated
// scene is another (teleop/expert_stage.h), so `record` drives the robot through the very
// command stage (ensembling, limits, safety) that `run` and `eval` use.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <span>
#include <vector>

#include "camera/frame.h"
#include "core/clock.h"

namespace omni::robot {

struct Observation {
  std::vector<Frame> frames;  // model view order
  std::vector<double> state;  // the robot's measured state when the frames were taken
};

// How long the parts of one act() took on the stopwatch (for the latency table).
struct ActTiming {
  Nanos mask = 0;       // preparing the input (masking and packing the views)
  Nanos inference = 0;  // computing the chunk
};

class ActionStage {
 public:
  virtual ~ActionStage() = default;
  // Actions per chunk (T); each action has the robot's DOF values.
  virtual std::size_t chunk_size() const = 0;
  // A new episode or trial starts: forget what the last one left (masks, statistics).
  virtual void reset() = 0;
  // The chunk for `observation` into `chunk` ([chunk_size][dof], app units). No heap
  // allocation after the first calls.
  virtual void act(const Observation& observation, std::span<float> chunk, ActTiming& timing) = 0;
  // For the annotated video, after act(): a view's keep-mask (null: none) and the spatial
  // attention ([views, h, w] in [0, 1]; empty: none).
  virtual const cv::Mat* mask(std::size_t /*view*/) const { return nullptr; }
  virtual std::span<const float> attention() const { return {}; }
  virtual int attention_height() const { return 0; }
  virtual int attention_width() const { return 0; }
};

}  // namespace omni::robot
