// `omni-robot eval`: closed-loop trials of the policy on the simulated robot in the synthetic
// scene, judged from the simulated world (eval/success_judge.h). Each trial builds its own
// rig (loop/rig.h: world seed S + i, the robot at the config's initial state) and runs the
// very stages `run` drives a robot with (capture, policy: mask + inference, command:
// ensembling, limits, safety), plus a judge stage at the camera rate, on the simulated clock:
// the same config, model and seeds give the same result. A trial ends at success or at its
// time limit.
//
//   eval:
//     trials: 20            # --trials
//     seed: 1000            # --seed: trial i's world is drawn from seed S + i (record's
//                           #   training worlds are scene.seed + episode: keep them apart)
//     time_limit_s: 10      # per trial
//     lift_m: 0.05          # success: the object held this far above its rest height ...
//     hold_s: 1.0           # ... for this long
//     video_trials: 2       # annotated.avi shows the first trials (0: no video)
//     actor: policy         # policy | expert: the scripted expert (teleop/scripted_expert.h)
//                           #   through the same stages: how well the demonstrations do
//
// The task section goes through the task interpreter (task/task_interpreter.h) once, at
// start; a backend that looks at images sees the first trial's first frames.
//
// Writes eval.json (with the task interpretation), annotated.avi and trials.png (every
// trial's end frame, head view, in a grid) into the output dir and prints the success table.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "eval/success_judge.h"
#include "eval/wilson_interval.h"
#include "loop/annotation_worker.h"
#include "loop/control_loop.h"
#include "loop/rig.h"
#include "modes.h"
#include "omni/durable_file.h"
#include "policy/policy.h"
#include "policy/policy_stage.h"
#include "task/task_interpreter.h"
#include "teleop/expert_stage.h"
#include "viz/annotator.h"
#include "viz/png_file.h"

namespace omni::robot {

namespace {

struct EvalSettings {
  int trials = 20;
  std::int64_t seed = 1000;
  double time_limit_s = 10, lift_m = 0.05, hold_s = 1.0;
  int video_trials = 2;
  bool expert = false;  // the scripted expert instead of the policy: the task's upper bound

  static EvalSettings from_config(const Params& eval) {
    EvalSettings s;
    s.expert = eval.choice("actor", {"policy", "expert"}, "policy") == "expert";
    const std::int64_t trials = eval.integer("trials", 20);
    if (trials < 1 || trials > 100000) eval.fail("trials", "must be from 1 to 100000");
    s.trials = static_cast<int>(trials);
    s.seed = eval.integer("seed", 1000);
    if (s.seed < 0 || s.seed > 2'000'000'000) eval.fail("seed", "must be from 0 to 2000000000");
    s.time_limit_s = eval.number("time_limit_s", 10);
    if (!(s.time_limit_s > 0 && s.time_limit_s <= 3600)) eval.fail("time_limit_s", "must be in (0, 3600] seconds");
    s.lift_m = eval.number("lift_m", 0.05);
    if (!(s.lift_m >= 0 && s.lift_m < 1)) eval.fail("lift_m", "must be in [0, 1) metres");
    s.hold_s = eval.number("hold_s", 1.0);
    if (!(s.hold_s >= 0 && s.hold_s <= 60)) eval.fail("hold_s", "must be in [0, 60] seconds");
    const std::int64_t video = eval.integer("video_trials", 2);
    if (video < 0) eval.fail("video_trials", "must be 0 (none) or a number of trials");
    s.video_trials = static_cast<int>(std::min<std::int64_t>(video, trials));
    eval.reject_unknown();
    return s;
  }
};

struct TrialResult {
  std::int64_t seed = 0;
  TrialOutcome outcome;
  double time_s = 0;
};

// One trial on `rig` (its world drawn for `seed`): the policy (or, without one, the
// scripted expert) through the control loop's stages plus the judge, until success or the
// time limit. `video`: the annotator of the first trials (null: none).
TrialResult run_trial(Rig& rig, std::int64_t seed, const EvalSettings& settings, const LoopSettings& loop_settings,
                      Policy* policy, ImagePipeline* pipeline, Annotator* video) {
  TrialResult result;
  result.seed = seed;
  SyntheticScene& scene = *rig.scene();
  std::optional<PolicyStage> policy_stage;
  std::optional<ExpertStage> expert_stage;
  ActionStage* actor = nullptr;
  if (policy) {
    actor = &policy_stage.emplace(*pipeline, *policy, rig.stopwatch());
  } else {
    actor = &expert_stage.emplace(scene, rig.robot().dof(), rig.stopwatch());
  }
  actor->reset();
  std::optional<AnnotationWorker> worker;
  if (video) worker.emplace(*video, true);
  LoopDevices devices;
  devices.cameras = rig.cameras();
  devices.actor = actor;
  devices.robot = &rig.robot();
  devices.annotation = worker ? &*worker : nullptr;
  ControlLoop loop(loop_settings, std::move(devices), rig.clock(), rig.stopwatch(), rig.robot_state(),
                   static_cast<std::size_t>(settings.time_limit_s * loop_settings.command_hz + 64));

  SuccessJudge judge(settings.lift_m, settings.hold_s);
  PeriodicStats judge_stats("judge", loop_settings.camera_period, 16);
  ScheduledStage judging{0, loop_settings.camera_period, &judge_stats, [&](Nanos deadline) {
                           result.time_s = to_seconds(deadline - loop.capture_start());
                           judge.observe(result.time_s, scene.hand_position(), scene.object_position(),
                                         scene.object_held(), scene.object_rest_height());
                         }};
  RunLimits limits;
  limits.duration = static_cast<Nanos>(settings.time_limit_s * 1e9);
  limits.should_stop = [&] { return judge.done() || stop_requested() || loop.input_ended(); };
  try {
    rig.drive(loop.schedule({judging}), limits);
  } catch (...) {
    loop.finish();
    throw;
  }
  loop.finish();
  if (worker) worker->finish();
  result.outcome = judge.outcome();
  return result;
}

// The end frame of a trial, labelled, for the strip.
cv::Mat end_frame(SyntheticScene& scene, cv::Size size, const TrialResult& r) {
  cv::Mat frame;
  scene.render(Viewpoint::kHead, size, frame);
  const std::string label = "seed " + std::to_string(r.seed) + ": " +
                            (r.outcome.success ? "success" : r.outcome.pick ? "pick" : r.outcome.target ? "target" : "miss");
  const cv::Scalar colour = r.outcome.success ? cv::Scalar(60, 200, 60) : cv::Scalar(40, 40, 230);
  cv::rectangle(frame, cv::Rect(0, 0, size.width, 14), cv::Scalar::all(0), cv::FILLED);
  cv::putText(frame, label, {3, 11}, cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
  return frame;
}

cv::Mat grid(const std::vector<cv::Mat>& tiles, int columns) {
  if (tiles.empty()) return {};
  const cv::Size tile = tiles.front().size();
  const int rows = (static_cast<int>(tiles.size()) + columns - 1) / columns;
  cv::Mat out(rows * tile.height, std::min<int>(columns, static_cast<int>(tiles.size())) * tile.width, CV_8UC3,
              cv::Scalar::all(0));
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    tiles[i].copyTo(out(cv::Rect(c * tile.width, r * tile.height, tile.width, tile.height)));
  }
  return out;
}

void print_table(const std::vector<TrialResult>& results) {
  const int n = static_cast<int>(results.size());
  std::printf("\n%-8s %6s %6s %8s  %s\n", "", "trials", "count", "rate", "95% interval (Wilson)");
  const auto row = [&](const char* name, auto&& reached) {
    const int k = static_cast<int>(std::count_if(results.begin(), results.end(), reached));
    const auto [lo, hi] = wilson_interval(k, n);
    std::printf("%-8s %6d %6d %7.1f%%  [%5.1f%%, %5.1f%%]\n", name, n, k, 100.0 * k / std::max(1, n), 100 * lo, 100 * hi);
  };
  row("target", [](const TrialResult& r) { return r.outcome.target; });
  row("pick", [](const TrialResult& r) { return r.outcome.pick; });
  row("success", [](const TrialResult& r) { return r.outcome.success; });
}

// eval.json's counts and per-trial results.
nlohmann::json results_json(const std::vector<TrialResult>& results) {
  const auto count = [&](bool TrialOutcome::*field) {
    return std::count_if(results.begin(), results.end(), [&](const TrialResult& r) { return r.outcome.*field; });
  };
  nlohmann::json json;
  json["trials"] = results.size();
  for (const auto& [name, field] : {std::pair{"target", &TrialOutcome::target}, std::pair{"pick", &TrialOutcome::pick},
                                    std::pair{"success", &TrialOutcome::success}}) {
    const int k = static_cast<int>(count(field));
    const auto [lo, hi] = wilson_interval(k, static_cast<int>(results.size()));
    json[name] = k;
    json[std::string(name) + "_interval"] = {lo, hi};  // 95% Wilson
  }
  json["seeds"] = nlohmann::json::array();
  json["per_trial"] = nlohmann::json::array();
  for (const TrialResult& r : results) {
    json["seeds"].push_back(r.seed);
    json["per_trial"].push_back({{"seed", r.seed},
                                 {"target", r.outcome.target},
                                 {"pick", r.outcome.pick},
                                 {"success", r.outcome.success},
                                 {"time_s", r.time_s},
                                 {"target_s", r.outcome.target_s},
                                 {"pick_s", r.outcome.pick_s},
                                 {"success_s", r.outcome.success_s}});
  }
  return json;
}

}  // namespace

int run_eval(const Params& config, const AppOptions& options) {
  // --- every section, checked before anything starts --------------------------------
  const EvalSettings settings = EvalSettings::from_config(config.child("eval"));
  TaskInterpreter interpreter(config.child("task"));
  const Params outputs_section = config.child("outputs");
  outputs_section.string("dir", "");
  outputs_section.flag("actions", true);
  outputs_section.flag("histogram", true);
  LoopSettings loop_settings = LoopSettings::from_config(config.child("rates"), config.child("smoothing"),
                                                         config.child("safety"), config.child("loop"));
  loop_settings.simulated = true;  // trials are judged on simulated time, whatever loop.clock says
  for (const char* other : {"record", "replay"}) config.child(other);
  if (!config.has("scene")) config.fail("scene", "missing: eval judges trials on the synthetic scene's world");
  config.child("scene"), config.child("robot"), config.list("cameras");  // the Rig's sections (it checks them)
  const Params masking_section = config.child("masking");
  const Params policy_section = config.child("policy");
  config.reject_unknown();

  // The policy (the expert needs none; its views are the config's cameras, in order).
  std::optional<Policy> policy;
  std::vector<std::string> views;
  Rig::RobotCheck fits;
  if (!settings.expert) {
    policy.emplace(policy_section, options.config_dir);
    views = policy->info().camera_names;
    fits = [info = policy->info()](const Params& robot_section, const Robot& robot) {
      check_policy_fits_robot(robot_section, info, robot);
    };
  }
  std::optional<Rig> rig(std::in_place, config, loop_settings, options.config_dir, views, 0, fits);
  if (views.empty()) views = rig->camera_names();
  const std::int64_t base_seed = rig->scene()->seed();
  const std::string scene_name = rig->scene()->name();
  const std::string actor_name = settings.expert ? std::string("scripted expert") : policy_section.string("model");
  // The interpreter sees the first trial's world (a rig of its own: trial 0 starts afresh).
  std::vector<cv::Mat> first_frames;
  if (interpreter.needs_frames()) {
    rig.emplace(config, loop_settings, options.config_dir, views, settings.seed - base_seed);
    first_frames = rig->first_frames();
  }
  const TaskInterpretation task = interpreter.interpret(
      views, policy ? std::optional(policy->info().task_names) : std::nullopt, std::move(first_frames),
      policy ? policy_section.string("task", "") : std::string());
  if (policy && !task.task.empty()) policy->set_task(task.task);
  std::optional<ImagePipeline> pipeline;
  if (policy) {
    const PolicyInfo& info = policy->info();
    pipeline.emplace(masking_section, task.prompts(), views, info.image_height, info.image_width, options.config_dir,
                     task.keep);
  }
  std::filesystem::create_directories(options.output_dir);
  const std::filesystem::path out(options.output_dir);
  Annotator annotator(outputs_section, options.output_dir, views, policy ? policy->info().chunk_size : 1,
                      static_cast<int>(rig->robot().dof()));
  outputs_section.reject_unknown();
  annotator.set_first_frame_caption(task.summary());

  if (!options.quiet) {
    std::printf("omni-robot eval: %d trials of %s, seeds %lld..%lld, %.0f s each, %s\n", settings.trials,
                scene_name.c_str(), static_cast<long long>(settings.seed),
                static_cast<long long>(settings.seed + settings.trials - 1), settings.time_limit_s, actor_name.c_str());
    for (const std::string& line : task.summary()) std::printf("  %s\n", line.c_str());
    std::fflush(stdout);
  }
  std::vector<TrialResult> results;
  std::vector<cv::Mat> end_frames;
  int successes = 0;
  for (int i = 0; i < settings.trials && !stop_requested(); ++i) {
    const std::int64_t seed = settings.seed + i;
    rig.emplace(config, loop_settings, options.config_dir, views, seed - base_seed);
    const TrialResult result = run_trial(*rig, seed, settings, loop_settings, policy ? &*policy : nullptr,
                                         pipeline ? &*pipeline : nullptr, i < settings.video_trials ? &annotator : nullptr);
    successes += result.outcome.success ? 1 : 0;
    end_frames.push_back(end_frame(*rig->scene(), rig->scene()->default_size(), result));
    results.push_back(result);
    if (!options.quiet) {
      std::printf("eval: trial %d/%d seed %lld: %-7s %4.1f s (target %s, pick %s)  success so far %d/%d (%.0f%%)\n", i + 1,
                  settings.trials, static_cast<long long>(result.seed), result.outcome.success ? "success" : "fail",
                  result.time_s, result.outcome.target ? "yes" : "no", result.outcome.pick ? "yes" : "no", successes,
                  i + 1, 100.0 * successes / (i + 1));
      std::fflush(stdout);
    }
  }
  const std::vector<std::string> pictures = annotator.finish();

  // --- report ------------------------------------------------------------------------------
  if (!options.quiet) print_table(results);
  nlohmann::json json = results_json(results);
  json["model"] = settings.expert ? std::string() : policy_section.string("model");
  json["actor"] = settings.expert ? "expert" : "policy";
  json["scene"] = scene_name;
  json["time_limit_s"] = settings.time_limit_s;
  json["task_interpretation"] = nlohmann::json::parse(task.json());
  json["stopped"] = static_cast<int>(results.size()) < settings.trials;
  const std::string strip = (out / "trials.png").string();
  if (!end_frames.empty()) {
    write_png(strip, grid(end_frames, 10));
    json["end_frames"] = strip;
  }
  json["video"] = pictures.empty() ? "" : pictures.front();
  const std::string json_path = (out / "eval.json").string();
  write_file_durably(json_path, json.dump(2) + "\n");
  if (!options.quiet) {
    std::printf("\neval: %s\n", json_path.c_str());
    if (!end_frames.empty()) std::printf("end frames: %s\n", strip.c_str());
    if (!pictures.empty()) std::printf("video (first %d trials): %s\n", settings.video_trials, pictures.front().c_str());
  }
  return 0;
}

}  // namespace omni::robot
