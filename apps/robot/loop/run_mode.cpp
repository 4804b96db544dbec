// `omni-robot run`: the closed loop on a robot (the simulated one or real drivers). Reads and
// checks every section first, then loads the model, builds the robot (not yet connected),
// the image pipeline and the outputs, opens the cameras, and only then connects and runs.
// On exit (duration, SIGINT/SIGTERM, end of input, or an error): hold, flush, close.
//
//   task:                        # the task interpreter (task/task_interpreter.h): at start, the
//     name: pick apple           #   instruction and the first frames -> the masking prompts per
//     keep: [hand, apple]        #   view (vision/image_pipeline.h) and the policy's task; printed,
//     instruction: ...           #   drawn on the first annotated frame, in metrics.json
//     interpreter: {...}
//   outputs:
//     dir: runs/latest           # relative to the config file; --output-dir overrides
//     actions: true              # actions.npy: every command sent (float64 [n, 1 + dof], col 0 = s)
//     histogram: true            # latency_histogram.png
//     ...                        # plus the annotator's keys (viz/annotator.h)
//   record: {...}  replay: {...}  eval: {...}   # other modes' sections: accepted and ignored here
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "loop/action_log.h"
#include "loop/annotation_worker.h"
#include "loop/control_loop.h"
#include "loop/rig.h"
#include "modes.h"
#include "policy/policy.h"
#include "policy/policy_stage.h"
#include "task/task_interpreter.h"
#include "viz/annotator.h"

namespace omni::robot {

namespace {

void print_report(const ControlLoop& loop, const AnnotationWorker& worker, const SafetyFilter& safety,
                  const ImagePipeline::Counters& masks) {
  std::printf("\nlatency (stage times on the wall clock; camera->command on the loop clock):\n");
  print_metrics_table(stdout, loop.metrics());
  std::printf("\n%s", loop.watchdog().report().c_str());
  std::printf("safety: %s\n", safety.summary().c_str());
  if (loop.camera_errors() > 0) {
    std::printf("cameras: %llu failed grabs (the loop held meanwhile); the first: %s\n",
                static_cast<unsigned long long>(loop.camera_errors()), loop.first_camera_error().c_str());
  }
  std::printf("annotation: %llu ticks drawn, %llu dropped (drawing was busy)\n",
              static_cast<unsigned long long>(worker.taken()), static_cast<unsigned long long>(worker.dropped()));
  std::printf("masks: %llu frames, %llu first-frame segmentations, %llu views re-initialized by the consistency check",
              static_cast<unsigned long long>(masks.frames), static_cast<unsigned long long>(masks.segmentations),
              static_cast<unsigned long long>(masks.reinitializations));
  if (!masks.last_mean_iou.empty()) {
    std::printf("; last mean IoU per view:");
    for (double iou : masks.last_mean_iou) std::printf(" %.3f", iou);
  }
  std::printf("\n");
}

}  // namespace

int run_closed_loop(const Params& config, const AppOptions& options) {
  // --- every section, checked before anything starts --------------------------------
  const Params policy_section = config.child("policy");
  const Params task_section = config.child("task");
  const Params masking_section = config.child("masking");
  const Params outputs_section = config.child("outputs");
  const LoopSettings settings = LoopSettings::from_config(config.child("rates"), config.child("smoothing"),
                                                          config.child("safety"), config.child("loop"));
  for (const char* other : {"record", "replay", "eval"}) config.child(other);
  config.child("scene"), config.child("robot"), config.list("cameras");  // the Rig's sections (it checks them)
  config.reject_unknown();

  TaskInterpreter interpreter(task_section);
  outputs_section.string("dir", "");  // main resolved it into options.output_dir
  const bool write_actions = outputs_section.flag("actions", true);
  const bool write_histogram = outputs_section.flag("histogram", true);

  // --- the model, the rig (robot not connected yet), the pipeline, the outputs --------
  Policy policy(policy_section, options.config_dir);
  const PolicyInfo& info = policy.info();
  const auto fits = [&info](const Params& robot_section, const Robot& robot) {
    check_policy_fits_robot(robot_section, info, robot);
  };
  Rig rig(config, settings, options.config_dir, info.camera_names, 0, fits);
  const TaskInterpretation task =
      interpreter.interpret(info.camera_names, info.task_names,
                            interpreter.needs_frames() ? rig.first_frames() : std::vector<cv::Mat>{},
                            policy_section.string("task", ""));
  if (!task.task.empty()) policy.set_task(task.task);
  ImagePipeline pipeline(masking_section, task.prompts(), info.camera_names, info.image_height, info.image_width,
                         options.config_dir, task.keep);
  PolicyStage policy_stage(pipeline, policy, rig.stopwatch());

  std::filesystem::create_directories(options.output_dir);
  Annotator annotator(outputs_section, options.output_dir, info.camera_names, info.chunk_size, info.action_dim);
  outputs_section.reject_unknown();
  annotator.set_first_frame_caption(task.summary());

  std::optional<ActionLog> actions;
  if (write_actions) actions.emplace((std::filesystem::path(options.output_dir) / "actions.npy").string(), rig.robot().dof());
  AnnotationWorker worker(annotator, settings.simulated);
  LoopDevices devices;
  devices.cameras = rig.cameras();
  devices.actor = &policy_stage;
  devices.robot = &rig.robot();
  devices.annotation = &worker;
  devices.actions = actions ? &*actions : nullptr;

  const std::size_t capacity =
      options.duration_s > 0 ? static_cast<std::size_t>(std::min(options.duration_s * settings.command_hz + 64.0, 1e6))
                             : std::size_t{1} << 16;
  ControlLoop loop(settings, std::move(devices), rig.clock(), rig.stopwatch(), rig.robot_state(), capacity);

  const std::string task_label = interpreter.name().empty() ? "" : " (" + interpreter.name() + ")";
  if (!options.quiet) {
    std::printf("omni-robot run: %zu views %dx%d, chunk %d, task %s%s, %s clock, camera %.0f Hz, policy %.0f Hz, command %.0f Hz\n",
                info.camera_names.size(), info.image_height, info.image_width, info.chunk_size,
                task.task.empty() ? "-" : task.task.c_str(), task_label.c_str(),
                settings.simulated ? "simulated" : "realtime", settings.camera_hz, settings.policy_hz, settings.command_hz);
    for (const std::string& line : task.summary()) std::printf("  %s\n", line.c_str());
    std::fflush(stdout);
  }
  RunLimits limits;
  limits.duration = static_cast<Nanos>(options.duration_s * 1e9);
  limits.should_stop = [&loop] { return stop_requested() || loop.input_ended(); };
  if (!options.quiet) {
    limits.progress = [&loop](Nanos elapsed) {
      const ControlLoop::Progress p = loop.progress();
      std::printf("  %5.1f s  commands %llu  holds %llu  link losses %llu  reconnects %llu\n", to_seconds(elapsed),
                  static_cast<unsigned long long>(p.commands_sent), static_cast<unsigned long long>(p.holds),
                  static_cast<unsigned long long>(p.link_losses), static_cast<unsigned long long>(p.reconnects));
      std::fflush(stdout);
    };
  }
  try {
    rig.drive(loop.schedule(), limits);
  } catch (...) {
    loop.finish();  // hold and close before the error reaches main
    throw;
  }
  loop.finish();
  if (actions) actions->close();  // reports a write error (finish() cannot)
  worker.finish();
  const std::vector<std::string> pictures = annotator.finish();

  // --- report ------------------------------------------------------------------------------
  print_report(loop, worker, loop.safety(), pipeline.counters());
  MetricCounters counters = loop.counters();
  counters.emplace_back("annotation_ticks_drawn", static_cast<double>(worker.taken()));
  counters.emplace_back("annotation_ticks_dropped", static_cast<double>(worker.dropped()));
  counters.emplace_back("mask_segmentations", static_cast<double>(pipeline.counters().segmentations));
  counters.emplace_back("mask_reinitializations", static_cast<double>(pipeline.counters().reinitializations));
  const std::filesystem::path out(options.output_dir);
  write_metrics_json((out / "metrics.json").string(), loop.metrics(), counters, {{"task_interpretation", task.json()}});
  std::printf("\nmetrics: %s\n", (out / "metrics.json").string().c_str());
  if (actions) std::printf("actions: %s (%zu commands)\n", actions->path().c_str(), actions->rows());
  if (write_histogram) {
    std::vector<std::pair<std::string, std::vector<double>>> series;
    for (const LatencySeries* s : loop.metrics().stages()) series.emplace_back(s->name(), s->samples_ms());
    const std::string png = (out / "latency_histogram.png").string();
    write_latency_histogram(png, series);
    std::printf("latency histogram: %s\n", png.c_str());
  }
  if (!pictures.empty()) std::printf("video: %s\n", pictures.front().c_str());
  if (pictures.size() > 1) std::printf("snapshots: %zu PNGs in %s\n", pictures.size() - 1, options.output_dir.c_str());
  return 0;
}

}  // namespace omni::robot
