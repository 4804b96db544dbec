// omni-robot record: demonstrations into ACT-layout HDF5 episodes, no policy.
//
//   record:
//     episodes: 1             # how many episodes (files episode_0.hdf5 ... in the output dir)
//     episode_s: 8            # seconds of each episode (the scripted expert picks and lifts in about 3)
//     reset_s: 2              # passive: unrecorded seconds before each episode for the operator
//                             #   to reset the scene (scripted: every episode starts from the
//                             #   config's initial state in its own world, scene.seed + i)
//     motion_threshold: 0.1   # keep a frame when the motion energy exceeds this (the paper's 0.1)
//     motion_units: degrees   # degrees (arm in deg, hand in % of travel) | app (rad, 0..1): see
//                             #   record/motion_filter.h for the rule and why degrees
//     teleop: auto            # scripted | passive | auto (scripted with the synthetic scene and
//                             #   only simulated limbs (LimbKind), else passive)
//     flush_every: 30         # kept frames between flushes (a crash loses at most these)
//     store: raw              # raw (the cameras' frames, ACT's layout) | masked (the masking
//                             #   section applied, background black: what the policy sees, so
//                             #   a policy trained on the files matches run and replay)
//
// The task section goes through the task interpreter (task/task_interpreter.h) at start: its
// prompts mask the frames of store: masked; the interpretation is printed and written to
// task_interpretation.json in the output dir; task.name is each episode's task attribute.
//
// scripted: the control loop's stages (loop/control_loop.h) with the closed-loop expert
// (teleop/scripted_expert.h) as the action stage: the robot is driven through the same
// ensembling, limits and safety as by the policy; the recorder (record/episode_recorder.h)
// stores each tick's frames, measured state and the expert's target.
// passive: one stage at rates.camera_hz reads the robot and the cameras; nothing is commanded.
// On the simulated clock (loop.clock: simulated) the same config records the same files, bit
// for bit. HDF5 allocates inside its calls; everything of ours is allocated before the first tick.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "loop/control_loop.h"
#include "loop/rig.h"
#include "modes.h"
#include "omni/durable_file.h"
#include "record/episode_recorder.h"
#include "task/task_interpreter.h"
#include "teleop/expert_stage.h"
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

// The scripted expert as the action stage, each tick also stored by the recorder.
class RecordingStage final : public ActionStage {
 public:
  RecordingStage(ExpertStage& expert, EpisodeRecorder& recorder) : expert_(expert), recorder_(recorder) {}
  std::size_t chunk_size() const override { return 1; }
  void reset() override {}
  void act(const Observation& observation, std::span<float> chunk, ActTiming& timing) override {
    expert_.act(observation, chunk, timing);
    recorder_.add(observation.frames, observation.state, expert_.last_target());
  }

 private:
  ExpertStage& expert_;
  EpisodeRecorder& recorder_;
};

std::string episode_path(const std::string& dir, int index) {
  return (std::filesystem::path(dir) / ("episode_" + std::to_string(index) + ".hdf5")).string();
}

}  // namespace

int run_record(const Params& config, const AppOptions& options) {
  // Every section first: a config error never leaves a device started.
  const Params record_section = config.child("record");
  const RecordSettings settings = RecordSettings::from_config(record_section);
  const LoopSettings loop_settings = LoopSettings::from_config(config.child("rates"), config.child("smoothing"),
                                                               config.child("safety"), config.child("loop"));
  TaskInterpreter interpreter(config.child("task"));
  const Params masking_section = config.child("masking");  // store: masked only
  const std::string output_dir = options.output_dir.empty() ? std::string(".") : options.output_dir;
  std::optional<Rig> rig(std::in_place, config, loop_settings, options.config_dir, std::vector<std::string>{}, 0);
  const std::vector<std::string> views = rig->camera_names();
  const std::size_t dof = rig->robot().dof();
  const bool simulated = rig->robot().simulated();
  const std::vector<bool> is_hand = rig->robot().hand_dofs();

  Teleop teleop = Teleop::kPassive;
  if (settings.teleop == "scripted" || (settings.teleop == "auto" && rig->scene() && simulated)) {
    if (!rig->scene()) record_section.fail("teleop", "scripted needs the synthetic scene (a scene section)");
    if (dof < SyntheticScene::kStateDim) {
      record_section.fail("teleop", "scripted needs a robot of at least " + std::to_string(SyntheticScene::kStateDim) +
                                        " DOF (arm 7 + hand 6)");
    }
    teleop = Teleop::kScripted;
  }
  for (const char* other : {"policy", "replay", "eval", "outputs"}) config.child(other);
  config.reject_unknown();

  // No policy here: the interpreter's task is recorded, not checked (nor used).
  const TaskInterpretation interpretation = interpreter.interpret(
      views, std::nullopt, interpreter.needs_frames() ? rig->first_frames() : std::vector<cv::Mat>{}, "");
  if (!options.quiet) {
    for (const std::string& line : interpretation.summary()) std::printf("record: %s\n", line.c_str());
    std::fflush(stdout);
  }
  // store: masked runs the policy's mask pipeline; only its masks are used.
  std::optional<ImagePipeline> masking;
  if (settings.store_masked) {
    masking.emplace(masking_section, interpretation.prompts(), views, 1, 1, options.config_dir, interpretation.keep);
  }

  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  check(!ec, output_dir + ": cannot create the output folder (" + ec.message() + ")");
  write_file_durably((std::filesystem::path(output_dir) / "task_interpretation.json").string(),
                     interpretation.json(2) + "\n");

  int written = 0;
  bool stopped = false, input_ended = false;
  double elapsed_s = 0;  // run time over all episodes, for --duration
  for (int e = 0; e < settings.episodes && !stopped && !input_ended; ++e) {
    if (e > 0) rig.emplace(config, loop_settings, options.config_dir, std::vector<std::string>{}, e);
    if (teleop == Teleop::kPassive && settings.reset_s > 0) {
      if (!options.quiet) {
        std::printf("record: episode %d/%d: reset the scene (%.1f s)\n", e + 1, settings.episodes, settings.reset_s);
        std::fflush(stdout);
      }
      Clock& clock = rig->clock();
      clock.sleep_until(clock.now() + static_cast<Nanos>(settings.reset_s * 1e9));
    }
    EpisodeRecorder recorder(episode_path(output_dir, e), views, dof, simulated, interpreter.name(),
                             MotionEnergyFilter(motion_energy_scale(is_hand, settings.units), settings.motion_threshold),
                             settings.flush_every, masking ? &*masking : nullptr);
    RunLimits limits;
    double episode_s = settings.episode_s;
    if (options.duration_s > 0) episode_s = std::min(episode_s, options.duration_s - elapsed_s);
    limits.duration = static_cast<Nanos>(episode_s * 1e9);
    const auto progress = [&, next = 1](Nanos t) mutable {
      if (options.quiet || to_seconds(t) < next) return;
      std::printf("record: episode %d/%d  t=%.1f/%.1f s  kept %llu/%llu frames\n", e + 1, settings.episodes,
                  to_seconds(t), settings.episode_s, static_cast<unsigned long long>(recorder.kept()),
                  static_cast<unsigned long long>(recorder.ticks()));
      std::fflush(stdout);
      ++next;
    };
    limits.progress = progress;

    if (teleop == Teleop::kScripted) {
      ExpertStage expert(*rig->scene(), dof, rig->stopwatch());
      RecordingStage recording(expert, recorder);
      LoopDevices devices;
      devices.cameras = rig->cameras();
      devices.actor = &recording;
      devices.robot = &rig->robot();
      ControlLoop loop(loop_settings, std::move(devices), rig->clock(), rig->stopwatch(), rig->robot_state(),
                       static_cast<std::size_t>(episode_s * loop_settings.command_hz + 64));
      limits.should_stop = [&loop] { return stop_requested() || loop.input_ended(); };
      try {
        rig->drive(loop.schedule(), limits);
      } catch (...) {
        loop.finish();
        throw;
      }
      loop.finish();
      input_ended = loop.input_ended();
    } else {
      // Nothing is commanded: one stage reads the robot, grabs every view and records.
      Robot& robot = rig->robot();
      std::vector<Frame> frames(views.size());
      std::vector<double> q(dof, 0.0);
      PeriodicStats stats("record", loop_settings.camera_period, 16);
      Schedule run;
      run.realtime_priority = loop_settings.realtime_priority;
      run.lock_memory = loop_settings.lock_memory;
      run.start = [&](Nanos t0) {
        robot.connect();
        return std::vector<ScheduledStage>{{t0, loop_settings.camera_period, &stats, [&](Nanos) {
                                              robot.read(q);
                                              rig->robot_state().write(q);
                                              const Nanos now = rig->clock().now();
                                              for (std::size_t c = 0; c < frames.size(); ++c) {
                                                if (!rig->cameras()[c]->grab(now, frames[c])) {
                                                  input_ended = true;
                                                  return;
                                                }
                                              }
                                              recorder.add(frames, q, {});
                                            }}};
      };
      limits.should_stop = [&] { return stop_requested() || input_ended; };
      try {
        rig->drive(run, limits);
      } catch (...) {
        robot.close();
        throw;
      }
      robot.close();
    }
    elapsed_s += episode_s;
    stopped = stop_requested() || (options.duration_s > 0 && elapsed_s >= options.duration_s);
    const std::size_t rows = recorder.close();
    if (rows > 0) {
      ++written;
      if (!options.quiet) {
        std::printf("record: wrote %s (%zu rows; %llu of %llu frames kept, %llu still frames dropped)\n",
                    recorder.path().c_str(), rows, static_cast<unsigned long long>(recorder.kept()),
                    static_cast<unsigned long long>(recorder.ticks()),
                    static_cast<unsigned long long>(recorder.ticks() - recorder.kept()));
        std::fflush(stdout);
      }
    }
  }
  if (!options.quiet) {
    std::printf("record: %d episode%s in %s%s%s\n", written, written == 1 ? "" : "s", output_dir.c_str(),
                stopped && written < settings.episodes ? " (stopped)" : "", input_ended ? " (input ended)" : "");
  }
  return 0;
}

}  // namespace omni::robot
