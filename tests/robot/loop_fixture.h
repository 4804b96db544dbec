// What the closed-loop tests share: a recorded-style deterministic camera ("test_pattern":
// each frame a function of its sequence number and the robot state it reads, with a skin
// coloured "hand" square and a red "apple" square for the masks), a config over the tiny
// policy and the simulated limbs, and readers for what a run writes (actions.npy, the
// counters of metrics.json).
#pragma once

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/params.h"
#include "modes.h"
#include "tiny_policy.h"

namespace omni::robot::testing {

// cameras[i]: {name, source: test_pattern, width, height, freeze_at_frame (optional: from
// that frame on every frame keeps the stamp of that frame: a stuck driver), fail_from_frame,
// fail_until_frame (optional: grabs in [from, until) throw, as an unplugged camera's do)}.
class TestPatternCamera final : public Camera {
 public:
  TestPatternCamera(const Params& params, const CameraContext& context)
      : name_(params.string("name")),
        size_(static_cast<int>(params.integer("width", 80)), static_cast<int>(params.integer("height", 64))),
        freeze_at_(params.integer("freeze_at_frame", -1)),
        fail_from_(params.integer("fail_from_frame", -1)),
        fail_until_(params.integer("fail_until_frame", -1)),
        read_state_(context.read_robot_state),
        state_(context.state_dim, 0.0),
        salt_(static_cast<int>(name_.size() * 37 % 255)) {}

  std::string_view name() const override { return name_; }

  bool grab(Nanos now, Frame& frame) override {
    const auto attempt = static_cast<std::int64_t>(attempts_++);
    if (fail_from_ >= 0 && attempt >= fail_from_ && attempt < fail_until_) {
      throw Error(name_ + ": VIDIOC_DQBUF failed: No such device (test pattern unplugged)");
    }
    if (read_state_) read_state_(state_);
    frame.bgr.create(size_, CV_8UC3);
    const int seq = static_cast<int>(sequence_);
    for (int y = 0; y < size_.height; ++y) {
      auto* row = frame.bgr.ptr<std::uint8_t>(y);
      for (int x = 0; x < size_.width; ++x) {
        row[3 * x + 0] = static_cast<std::uint8_t>((x * 3 + seq) & 0x3f);
        row[3 * x + 1] = static_cast<std::uint8_t>((y * 5 + salt_) & 0x3f);
        row[3 * x + 2] = static_cast<std::uint8_t>(((x + y) * 2) & 0x3f);
      }
    }
    const auto at = [&](double v, int extent) {
      return static_cast<int>((0.5 + 0.3 * std::sin(v)) * extent);
    };
    const int s = size_.width / 6;
    const int hx = at(state_.empty() ? 0 : state_[0] + 0.1 * seq, size_.width - s);
    const int hy = at(state_.size() > 7 ? state_[7] * 2 : 0, size_.height - s);
    cv::rectangle(frame.bgr, cv::Rect(hx, hy, s, s), cv::Scalar(120, 170, 230), cv::FILLED);   // hand
    cv::rectangle(frame.bgr, cv::Rect(size_.width / 2, size_.height / 3, s, s), cv::Scalar(30, 30, 200), cv::FILLED);  // apple
    if (freeze_at_ < 0 || static_cast<std::int64_t>(sequence_) <= freeze_at_) frozen_stamp_ = now;
    frame.stamp = frozen_stamp_;
    frame.sequence = sequence_++;
    return true;
  }

 private:
  std::string name_;
  cv::Size size_;
  std::int64_t freeze_at_, fail_from_, fail_until_;
  std::uint64_t attempts_ = 0;
  std::function<void(std::span<double>)> read_state_;
  std::vector<double> state_;
  int salt_;
  std::uint64_t sequence_ = 0;
  Nanos frozen_stamp_ = 0;
};

inline void register_test_pattern_camera() {
  static const CameraRegistry::Registration registration{
      "test_pattern", [](const Params& params, const CameraContext& context) -> std::unique_ptr<Camera> {
        return std::make_unique<TestPatternCamera>(params, context);
      }};
}

// The tiny policy (views cam_high, cam_wrist) on the simulated 7 + 6 DOF robot with wide
// limits (the untrained tiny policy's actions span about +-2), the simulated clock,
// masking in the paper's background mode, no pictures. arm_extra: more keys for the arm's
// mapping ("link_loss_at_s: 1.0, ").
inline std::string loop_config(const std::string& model, const std::string& arm_extra = "") {
  return R"(
cameras:
  - {name: cam_wrist, source: test_pattern, width: 80, height: 64}
  - {name: cam_high, source: test_pattern, width: 80, height: 64}
robot:
  limbs:
    - {driver: sim_arm, name: arm, time_constant_s: 0.05, max_velocity: 3.0, )" + arm_extra + R"(
       limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1],
                max_step: 0.5, max_velocity: 2.0, max_acceleration: 20.0}}
    - {driver: sim_hand, name: hand, time_constant_s: 0.05, max_velocity: 3.0,
       limits: {lower: [-3.1, -3.1, -3.1, -3.1, -3.1, -3.1], upper: [3.1, 3.1, 3.1, 3.1, 3.1, 3.1],
                max_step: 0.5, max_velocity: 2.0, max_acceleration: 20.0}}
policy: {model: ")" + model + R"(", task: task_a}
task: {keep: [hand, apple]}
masking: {mode: background, hand_dilation_px: 3, segmenter: {kind: color}, tracker: {kind: flow}}
rates: {camera_hz: 30, policy_hz: 30, command_hz: 100}
loop: {clock: simulated}
outputs: {video: false, snapshot_every: 0, histogram: false}
)";
}

// Runs `omni-robot run` in-process on config + overrides; returns its exit code.
inline int run_loop(const std::string& config, const std::vector<std::string>& overrides,
                    const std::filesystem::path& output_dir, double duration_s) {
  register_test_pattern_camera();
  YAML::Node root = YAML::Load(config);
  for (const std::string& o : overrides) apply_override(root, o);
  AppOptions options;
  options.output_dir = output_dir.string();
  options.duration_s = duration_s;
  options.quiet = true;
  return run_closed_loop(Params(root, ""), options);
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// actions.npy rows: [time_s, command...].
inline std::vector<std::vector<double>> read_actions(const std::filesystem::path& path, std::size_t dof) {
  const std::string bytes = read_file(path);
  std::vector<std::vector<double>> rows;
  if (bytes.size() < 10) return rows;
  const std::size_t header = 10 + static_cast<unsigned char>(bytes[8]) + 256 * static_cast<unsigned char>(bytes[9]);
  const std::size_t row_bytes = (dof + 1) * sizeof(double);
  for (std::size_t off = header; off + row_bytes <= bytes.size(); off += row_bytes) {
    std::vector<double> row(dof + 1);
    std::memcpy(row.data(), bytes.data() + off, row_bytes);
    rows.push_back(std::move(row));
  }
  return rows;
}

// A named counter of metrics.json ("counters": {"name": value}); -1 when absent.
inline double metric_counter(const std::filesystem::path& metrics_json, const std::string& name) {
  const std::string text = read_file(metrics_json);
  const std::size_t at = text.find("\"" + name + "\": ");
  if (at == std::string::npos) return -1;
  return std::strtod(text.c_str() + at + name.size() + 4, nullptr);
}

}  // namespace omni::robot::testing
