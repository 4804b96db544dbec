// omni-robot record: demonstrations into ACT-layout HDF5 episodes, no policy.
//
//   record:
//     episodes: 1             # how many episodes (files episode_0.hdf5 ... in the output dir)
//     episode_s: 8            # seconds of each episode (the scripted demonstration takes 6.5)
//     reset_s: 2              # unrecorded seconds before each episode: the scripted teleoperator
//                             #   drives the robot home, a human operator resets the scene
//     motion_threshold: 0.1   # keep a frame when the motion energy exceeds this (the paper's 0.1)
//     motion_units: degrees   # degrees (arm in deg, hand in % of travel) | app (rad, 0..1): see
//                             #   record/motion_filter.h for the rule and why degrees
//     teleop: auto            # scripted | passive | auto (scripted with the synthetic scene and
//                             #   only simulated limbs, else passive)
//     flush_every: 30         # kept frames between flushes (a crash loses at most these)
//     store: raw              # raw (the cameras' frames, ACT's layout) | masked (the masking
//                             #   section applied, background black: what the policy sees, so
//                             #   a policy trained on the files matches run and replay)
//
// One periodic loop at rates.camera_hz on absolute deadlines (the simulated clock when
// loop.clock is simulated: the same config records the same files bit for bit). Each tick:
// read the robot (q), let the teleoperator act, grab one frame per camera (showing q), and
// keep the tick when the motion filter says so:
//   scripted  SyntheticScene::demonstration_target drives the simulated robot; the row is
//             (frames, qpos = q, action = the target commanded at this tick).
//   passive   a human moves the robot (by hand or a leader arm); nothing is commanded and the
//             action of a kept row is the state of the NEXT kept row (what the robot went
//             to), the last row's action its own state.
// HDF5 allocates inside its calls; everything of ours is allocated before the first tick.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/synthetic_scene.h"
#include "core/clock.h"
#include "loop/control_loop.h"
#include "modes.h"
#include "record/episode_file.h"
#include "record/motion_filter.h"
#include "robot/robot.h"
#include "vision/image_pipeline.h"

namespace omni::robot {

namespace {

enum class Teleop { kScripted, kPassive };

struct RecordSettings {
  int episodes = 1;
  double episode_s = 8, reset_s = 2;
  double motion_threshold = 0.1;
  MotionUnits units = MotionUnits::kDegrees;
  std::string teleop = "auto";
  int flush_every = 30;
  // raw: the cameras' frames (ACT's layout); masked: the frames as the policy will see them
  // (the masking section applied, background black), so training sees what inference sees.
  bool store_masked = false;

  static RecordSettings from_config(const Params& record) {
    RecordSettings s;
    const std::int64_t episodes = record.integer("episodes", 1);
    if (episodes < 1 || episodes > 100000) record.fail("episodes", "must be from 1 to 100000");
    s.episodes = static_cast<int>(episodes);
    s.episode_s = record.number("episode_s", 8);
    if (!(s.episode_s > 0 && s.episode_s <= 86400)) record.fail("episode_s", "must be in (0, 86400] seconds");
    s.reset_s = record.number("reset_s", 2);
    if (!(s.reset_s >= 0 && s.reset_s <= 3600)) record.fail("reset_s", "must be in [0, 3600] seconds");
    s.motion_threshold = record.number("motion_threshold", 0.1);
    if (!(s.motion_threshold >= 0) || !std::isfinite(s.motion_threshold)) {
      record.fail("motion_threshold", "must be a number >= 0");
    }
    s.units = record.choice("motion_units", {"degrees", "app"}, "degrees") == "app" ? MotionUnits::kApp
                                                                                     : MotionUnits::kDegrees;
    s.teleop = record.choice("teleop", {"auto", "scripted", "passive"}, "auto");
    const std::int64_t flush = record.integer("flush_every", 30);
    if (flush < 1) record.fail("flush_every", "must be at least 1");
    s.flush_every = static_cast<int>(flush);
    s.store_masked = record.choice("store", {"raw", "masked"}, "raw") == "masked";
    record.reject_unknown();
    return s;
  }
};

bool is_hand_driver(const std::string& driver) {
  return driver == "sim_hand" || driver == "inspire" || driver == "linkerhand";
}

// Per DOF of the robot: is it a hand DOF (its limb's driver is a hand, or the limb's name says
// "hand")? Also whether every limb is simulated.
std::vector<bool> hand_dofs(const Params& robot_section, Robot& robot, bool& all_simulated) {
  const std::vector<Params> specs = robot_section.list("limbs");
  std::vector<bool> is_hand;
  all_simulated = true;
  for (std::size_t i = 0; i < robot.num_limbs() && i < specs.size(); ++i) {
    const std::string driver = specs[i].string("driver");
    const bool hand = is_hand_driver(driver) || std::string(robot.limb(i).name()).find("hand") != std::string::npos;
    all_simulated = all_simulated && driver.rfind("sim_", 0) == 0;
    is_hand.insert(is_hand.end(), robot.limb(i).dof(), hand);
  }
  return is_hand;
}

// Holds and closes the robot however the recording ends.
struct RobotStop {
  Robot& robot;
  ~RobotStop() {
    robot.hold();
    robot.close();
  }
};

std::string episode_path(const std::string& dir, int index) {
  return (std::filesystem::path(dir) / ("episode_" + std::to_string(index) + ".hdf5")).string();
}

}  // namespace

int run_record(const Params& config, const AppOptions& options) {
  // Every section first: a config error never leaves a device started.
  const RecordSettings settings = RecordSettings::from_config(config.child("record"));
  const LoopSettings loop = LoopSettings::from_config(config.child("rates"), config.child("smoothing"),
                                                      config.child("safety"), config.child("loop"));
  const Params task_section = config.child("task");
  const std::string task = task_section.string("name", "");
  const std::vector<std::string> keep = task_section.strings("keep", {"hand"});
  const std::vector<Params> camera_specs = config.list("cameras");
  if (camera_specs.empty()) config.fail("cameras", "missing (record needs at least one camera)");
  const std::string output_dir = options.output_dir.empty() ? std::string(".") : options.output_dir;

  std::unique_ptr<Clock> clock;
  if (loop.simulated) {
    clock = std::make_unique<SimulatedClock>();
  } else {
    clock = std::make_unique<RealtimeClock>();
  }
  std::shared_ptr<SyntheticScene> scene;
  if (config.has("scene")) scene = std::make_shared<SyntheticScene>(config.child("scene"));

  const Params robot_section = config.child("robot");
  std::unique_ptr<Robot> robot = make_robot(robot_section, LimbContext{clock.get(), options.config_dir, loop.camera_period});
  const std::size_t dof = robot->dof();
  bool all_simulated = false;
  const std::vector<bool> is_hand = hand_dofs(robot_section, *robot, all_simulated);

  Teleop teleop = Teleop::kPassive;
  if (settings.teleop == "scripted" || (settings.teleop == "auto" && scene && all_simulated)) {
    if (!scene) config.child("record").fail("teleop", "scripted needs the synthetic scene (a scene section)");
    if (dof < SyntheticScene::kStateDim) {
      config.child("record").fail("teleop", "scripted needs a robot of at least " +
                                                std::to_string(SyntheticScene::kStateDim) + " DOF (arm 7 + hand 6)");
    }
    teleop = Teleop::kScripted;
  }

  // The state the synthetic views draw: the q of the current tick.
  std::vector<double> state(dof, 0.0);
  CameraContext camera_context;
  camera_context.clock = clock.get();
  camera_context.read_robot_state = [&state](std::span<double> out) {
    std::copy_n(state.begin(), std::min(out.size(), state.size()), out.begin());
  };
  camera_context.state_dim = dof;
  camera_context.scene = scene;
  camera_context.config_dir = options.config_dir;
  std::vector<std::unique_ptr<Camera>> cameras;
  std::vector<std::string> view_names;
  for (const Params& spec : camera_specs) {
    cameras.push_back(open_camera(spec, camera_context));
    view_names.emplace_back(cameras.back()->name());
  }
  // store: masked runs the policy's mask pipeline; only its masks are used (the packed
  // 1x1 image it also makes is not).
  std::optional<ImagePipeline> pipeline;
  std::vector<std::uint8_t> packed_scratch(3 * cameras.size());
  if (settings.store_masked) pipeline.emplace(config.child("masking"), keep, view_names, 1, 1, options.config_dir);

  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  check(!ec, output_dir + ": cannot create the output folder (" + ec.message() + ")");

  // Everything the loop touches, allocated once.
  std::vector<Frame> frames(cameras.size());
  std::vector<cv::Mat> frame_images(cameras.size()), pending_images(cameras.size()), masked_images(cameras.size());
  std::vector<double> q(dof, 0.0), target(dof, 0.0), pending_q(dof, 0.0);
  const JointLimits& limits = robot->limits();
  MotionEnergyFilter filter(motion_energy_scale(is_hand, settings.units), settings.motion_threshold);

  robot->connect();
  RobotStop stop_robot{*robot};
  const Nanos period = loop.camera_period;
  // Whole ticks, counted (not time compared: 30 Hz periods are rounded nanoseconds).
  const std::int64_t episode_ticks = std::max<std::int64_t>(1, std::llround(settings.episode_s * loop.camera_hz));
  const std::int64_t reset_ticks = std::llround(settings.reset_s * loop.camera_hz);
  const Nanos start = clock->now();
  Nanos deadline = start;
  std::uint64_t missed_deadlines = 0;
  bool input_ended = false, stopped = false;
  const auto out_of_time = [&](Nanos now) {
    return options.duration_s > 0 && to_seconds(now - start) >= options.duration_s;
  };

  // One tick: wait for the deadline, read q, let the teleoperator act, grab every view.
  // The demonstration's time is this tick's time since `phase_start`; false: the input ended.
  const auto tick = [&](Nanos phase_start, bool resetting) -> bool {
    deadline += period;
    clock->sleep_until(deadline);
    const Nanos now = clock->now();
    while (now - deadline >= period) {  // late by a whole period: skip, do not catch up
      deadline += period;
      ++missed_deadlines;
    }
    const double t = to_seconds(now - phase_start);
    robot->read(q);
    std::copy(q.begin(), q.end(), state.begin());
    if (teleop == Teleop::kScripted) {
      if (resetting) {
        std::copy(scene->home().begin(), scene->home().end(), target.begin());
        std::copy(q.begin() + SyntheticScene::kStateDim, q.end(), target.begin() + SyntheticScene::kStateDim);
      } else {
        scene->demonstration_target(q, t, target);
      }
      for (std::size_t d = 0; d < dof; ++d) target[d] = std::clamp(target[d], limits.lower[d], limits.upper[d]);
      robot->command(target);
    }
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      if (!cameras[c]->grab(now, frames[c])) return false;
      frame_images[c] = frames[c].bgr;  // a header: shares the camera's buffer
    }
    if (pipeline) {
      pipeline->process(frames, packed_scratch);
      for (std::size_t c = 0; c < cameras.size(); ++c) {
        masked_images[c].create(frames[c].bgr.size(), CV_8UC3);
        masked_images[c].setTo(cv::Scalar::all(0));
        frames[c].bgr.copyTo(masked_images[c], pipeline->mask(c));
        frame_images[c] = masked_images[c];
      }
    }
    return true;
  };

  int written = 0;
  for (int e = 0; e < settings.episodes && !input_ended && !stopped; ++e) {
    // Reset phase (not recorded).
    const Nanos reset_start = clock->now();
    if (!options.quiet && settings.reset_s > 0) {
      std::printf("record: episode %d/%d: %s for %.1f s\n", e + 1, settings.episodes,
                  teleop == Teleop::kScripted ? "moving home" : "reset the scene", settings.reset_s);
      std::fflush(stdout);
    }
    for (std::int64_t k = 0; k < reset_ticks; ++k) {
      if (stop_requested() || out_of_time(clock->now())) {
        stopped = true;
        break;
      }
      if (!tick(reset_start, true)) {
        input_ended = true;
        break;
      }
    }
    if (input_ended || stopped) break;

    const std::string path = episode_path(output_dir, e);
    std::unique_ptr<EpisodeWriter> writer;
    filter.reset();
    if (pipeline) pipeline->reset();  // a new scene: segment the first frame again
    bool has_pending = false;
    std::uint64_t ticks = 0, kept = 0;
    int next_progress = 1;
    const Nanos episode_start = clock->now();
    for (std::int64_t k = 0; k < episode_ticks; ++k) {
      const double t = to_seconds(clock->now() - episode_start);
      if (stop_requested() || out_of_time(clock->now())) {
        stopped = true;
        break;
      }
      if (!tick(episode_start, false)) {
        input_ended = true;
        break;
      }
      ++ticks;
      if (filter.keep(q)) {
        if (!writer) {
          std::vector<EpisodeCamera> layout;
          for (std::size_t c = 0; c < cameras.size(); ++c) {
            layout.push_back({std::string(cameras[c]->name()), frames[c].bgr.rows, frames[c].bgr.cols});
          }
          writer = std::make_unique<EpisodeWriter>(path, std::move(layout), dof, all_simulated, task);
        }
        if (teleop == Teleop::kScripted) {
          writer->append(frame_images, q, target);
        } else {
          if (has_pending) writer->append(pending_images, pending_q, q);
          for (std::size_t c = 0; c < cameras.size(); ++c) frame_images[c].copyTo(pending_images[c]);
          std::copy(q.begin(), q.end(), pending_q.begin());
          has_pending = true;
        }
        ++kept;
        if (kept % static_cast<std::uint64_t>(settings.flush_every) == 0) writer->flush();
      }
      if (!options.quiet && t >= next_progress) {
        std::printf("record: episode %d/%d  t=%.1f/%.1f s  kept %llu/%llu frames\n", e + 1, settings.episodes, t,
                    settings.episode_s, static_cast<unsigned long long>(kept), static_cast<unsigned long long>(ticks));
        std::fflush(stdout);
        ++next_progress;
      }
    }
    if (writer) {
      if (has_pending) writer->append(pending_images, pending_q, pending_q);  // the last row holds
      const std::size_t length = writer->length();
      writer->close();
      ++written;
      if (!options.quiet) {
        std::printf("record: wrote %s (%zu rows; %llu of %llu frames kept, %llu still frames dropped)\n", path.c_str(),
                    length, static_cast<unsigned long long>(kept), static_cast<unsigned long long>(ticks),
                    static_cast<unsigned long long>(ticks - kept));
        std::fflush(stdout);
      }
    }
  }
  if (!options.quiet) {
    std::printf("record: %d episode%s in %s%s%s; %llu missed deadlines\n", written, written == 1 ? "" : "s",
                output_dir.c_str(), stopped ? " (stopped)" : "", input_ended ? " (input ended)" : "",
                static_cast<unsigned long long>(missed_deadlines));
  }
  return 0;
}

}  // namespace omni::robot
