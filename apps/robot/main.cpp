// omni-robot: the OminiAdapt robot app. Parses the command line, loads the YAML config,
// applies the overrides, installs the stop handlers and runs one mode (modes.h).
// Exit codes: 0 done, 1 a runtime error (device, model, file), 2 a usage or config error.
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/config_file.h"
#include "core/params.h"
#include "modes.h"
#include "stop_signal.h"

namespace {

using omni::robot::ConfigError;

constexpr const char* kUsage = R"(usage: omni-robot run|record|replay|eval --config FILE [options]

modes:
  run      the closed loop: cameras -> masks -> policy -> smoothing -> safety -> robot
  record   teleoperation / recording without the policy (ACT-layout HDF5 episodes)
  replay   the policy over recorded episodes: per-joint action error against the recording
  eval     closed-loop trials in the synthetic scene: target / pick / success rates

options:
  --config FILE         the YAML config (examples: apps/robot/configs/)
  --set KEY=VALUE       override one config key (repeatable), e.g. --set rates.policy_hz=15
  --task NAME           the policy's task (DABN), same as --set policy.task=NAME; it wins over
                        the task interpreter's task
  --instruction TEXT    run, record, eval: the task in words for the task interpreter (the
                        segmentation prompts per view, the task), same as task.instruction
  --dabn freeze|adapt   DABN statistics, same as --set policy.dabn=...
  --duration S          stop after S seconds (0: until Ctrl-C or the end of the input)
  --output-dir DIR      metrics, actions, video, recordings (default: the config's
                        outputs.dir, else runs/latest)
  --trials N            eval: how many trials, same as --set eval.trials=N
  --seed S              eval: trial i's world is drawn from seed S + i (eval.seed)
  --quiet               no progress lines
  --help                this text; `omni-robot MODE --help` for one mode

Ctrl-C (SIGINT) or SIGTERM stops cleanly: the robot holds, recordings are flushed,
devices closed.
)";

constexpr const char* kRunHelp = R"(usage: omni-robot run --config FILE [--set KEY=VALUE]... [--task NAME] [--instruction TEXT]
                      [--dabn freeze|adapt] [--duration S] [--output-dir DIR] [--quiet]

Runs the closed loop on the robot the config's robot section describes (sim_arm/sim_hand
for the simulated robot). Three periodic threads (loop.clock: realtime) or one simulated
clock (loop.clock: simulated: same input, same actions, bit for bit). At start the task
interpreter (the config's task section, --instruction) turns the instruction and the first
frames into the masking prompts per view and the policy's task. At exit it prints the
latency table (per stage p50/p99/max, deadline misses, jitter) and writes metrics.json
(with the task interpretation), actions.npy, latency_histogram.png and the annotated video
into the output dir.
)";

constexpr const char* kRecordHelp = R"(usage: omni-robot record --config FILE [--set KEY=VALUE]... [--instruction TEXT] [--duration S]
                         [--output-dir DIR] [--quiet]

Records ACT-layout HDF5 episodes (/observations/images/<cam>, /observations/qpos, /action)
from the cameras and the robot without running the policy; the config's record section
says how (see apps/robot/configs/). The task interpreter's prompts mask the stored frames
with record.store: masked; the interpretation goes to task_interpretation.json.
)";

constexpr const char* kReplayHelp = R"(usage: omni-robot replay --config FILE [--set KEY=VALUE]... [--task NAME] [--dabn freeze|adapt] [--output-dir DIR] [--quiet]

Runs the policy over recorded episodes (the config's replay section) and reports the
per-joint action error against the recorded actions (a table and JSON): the first action
and the ensembled one, and the chunk's steps k = T/2 and k = T against the actions recorded then.
)";

constexpr const char* kEvalHelp = R"(usage: omni-robot eval --config FILE [--trials N] [--seed S] [--output-dir DIR] [--task NAME]
                       [--instruction TEXT] [--dabn freeze|adapt] [--set KEY=VALUE]... [--quiet]

Runs N closed-loop trials of the policy on the simulated robot in the synthetic scene (the
config's scene section: apps/robot/configs/sim.yaml is the training distribution,
sim_new_scene.yaml, sim_obstruction.yaml and sim_dynamic.yaml the paper's test conditions),
each in a new world (seeds S, S+1, ...), on the simulated clock with the stages `run` uses:
capture, masking, policy, ensembling, limits, safety (--set eval.actor=expert: the scripted
expert instead of the policy). A trial ends at success (the apple held 5 cm above the
table for 1 s) or at its time limit. Prints the target / pick / success table with 95%
Wilson intervals and writes eval.json, trials.png (every trial's end frame) and
annotated.avi (the first trials) into the output dir. Same config, model and seed: same
result.
)";

struct UsageError {
  std::string message;
};

struct CommandLine {
  std::string mode;
  std::string config;
  std::vector<std::string> overrides;
  std::string instruction;  // --instruction: task.instruction, set after the overrides
  std::string output_dir;
  double duration_s = 0;
  bool quiet = false;
  bool help = false;
};

const char* mode_help(const std::string& mode) {
  if (mode == "run") return kRunHelp;
  if (mode == "record") return kRecordHelp;
  if (mode == "replay") return kReplayHelp;
  if (mode == "eval") return kEvalHelp;
  return kUsage;
}

CommandLine parse_command_line(int argc, char** argv) {
  CommandLine cl;
  std::vector<std::string_view> args(argv + 1, argv + argc);
  std::size_t i = 0;
  if (!args.empty() && (args[0] == "run" || args[0] == "record" || args[0] == "replay" || args[0] == "eval")) {
    cl.mode = args[i++];
  }
  const auto value = [&](std::string_view flag) -> std::string {
    if (i + 1 >= args.size()) throw UsageError{std::string(flag) + " needs a value"};
    return std::string(args[++i]);
  };
  for (; i < args.size(); ++i) {
    const std::string_view a = args[i];
    if (a == "--help" || a == "-h") {
      cl.help = true;
    } else if (a == "--config") {
      cl.config = value(a);
    } else if (a == "--set") {
      cl.overrides.push_back(value(a));
    } else if (a == "--task") {
      cl.overrides.push_back("policy.task=" + value(a));
    } else if (a == "--instruction") {
      cl.instruction = value(a);
      if (cl.instruction.find_first_not_of(" \t\r\n") == std::string::npos) throw UsageError{"--instruction needs a text"};
      if (cl.mode == "replay") throw UsageError{"--instruction is for run, record and eval (replay masks with task.keep)"};
    } else if (a == "--dabn") {
      const std::string mode = value(a);
      if (mode != "freeze" && mode != "adapt") throw UsageError{"--dabn takes freeze or adapt, got '" + mode + "'"};
      cl.overrides.push_back("policy.dabn=" + mode);
    } else if (a == "--duration") {
      const std::string text = value(a);
      char* end = nullptr;
      const double s = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !(s >= 0) || s > 1e7) {
        throw UsageError{"--duration takes seconds (a number >= 0), got '" + text + "'"};
      }
      cl.duration_s = s;
    } else if (a == "--trials" || a == "--seed") {
      const std::string text = value(a);
      char* end = nullptr;
      const long long n = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || n < (a == "--trials" ? 1 : 0) || n > 2'000'000'000) {
        throw UsageError{std::string(a) + " takes a whole number" + (a == "--trials" ? " >= 1" : " >= 0") + ", got '" + text + "'"};
      }
      cl.overrides.push_back(std::string(a == "--trials" ? "eval.trials=" : "eval.seed=") + text);
    } else if (a == "--output-dir") {
      cl.output_dir = value(a);
    } else if (a == "--quiet") {
      cl.quiet = true;
    } else if (cl.mode.empty() && !a.starts_with("-")) {
      throw UsageError{"unknown mode '" + std::string(a) + "' (run, record, replay or eval)"};
    } else {
      throw UsageError{"unknown option '" + std::string(a) + "'"};
    }
  }
  return cl;
}

// outputs.dir from the config (relative to the config's folder), unless --output-dir.
std::string output_dir(const CommandLine& cl, const YAML::Node& root, const std::string& config_dir) {
  if (!cl.output_dir.empty()) return cl.output_dir;
  // (yaml-cpp: a missing key is an invalid node; only IsDefined() may be asked of it.)
  const YAML::Node outputs = root["outputs"];
  if (!outputs.IsDefined() || !outputs.IsMap()) return "runs/latest";
  const YAML::Node dir_node = outputs["dir"];
  if (dir_node.IsDefined() && dir_node.IsScalar()) {
    const std::filesystem::path dir = dir_node.Scalar();
    return dir.is_absolute() ? dir.string() : (std::filesystem::path(config_dir) / dir).string();
  }
  return "runs/latest";
}

// --instruction TEXT as task.instruction: the text as it is (no YAML parsing, unlike --set).
void set_instruction(YAML::Node& root, const std::string& text) {
  const YAML::Node task = root["task"];
  if (task.IsDefined() && !task.IsNull() && !task.IsMap()) {
    throw ConfigError("task: expected a mapping (for --instruction), got something else");
  }
  if (!task.IsDefined() || task.IsNull()) root["task"] = YAML::Node(YAML::NodeType::Map);
  root["task"]["instruction"] = text;
}

int run(const CommandLine& cl) {
  YAML::Node root = omni::robot::load_config_file(cl.config);
  for (const std::string& assignment : cl.overrides) omni::robot::apply_override(root, assignment);
  if (!cl.instruction.empty()) set_instruction(root, cl.instruction);
  const omni::robot::Params config(root, "");

  omni::robot::AppOptions options;
  options.config_dir = std::filesystem::absolute(cl.config).parent_path().string();
  options.output_dir = output_dir(cl, root, options.config_dir);
  options.duration_s = cl.duration_s;
  options.quiet = cl.quiet;

  omni::robot::install_stop_handlers();
  if (cl.mode == "run") return omni::robot::run_closed_loop(config, options);
  if (cl.mode == "record") return omni::robot::run_record(config, options);
  if (cl.mode == "eval") return omni::robot::run_eval(config, options);
  return omni::robot::run_replay(config, options);
}

}  // namespace

int main(int argc, char** argv) {
  CommandLine cl;
  try {
    cl = parse_command_line(argc, argv);
    if (cl.help) {
      std::fputs(mode_help(cl.mode), stdout);
      return 0;
    }
    if (cl.mode.empty()) throw UsageError{"no mode given (run, record, replay or eval)"};
    if (cl.config.empty()) throw UsageError{"no config given (--config FILE)"};
  } catch (const UsageError& e) {
    std::fprintf(stderr, "omni-robot: %s\n(see omni-robot --help)\n", e.message.c_str());
    return 2;
  }
  try {
    return run(cl);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "omni-robot: config: %s\n", e.what());
    return 2;
  } catch (const omni::Error& e) {
    std::fprintf(stderr, "omni-robot: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omni-robot: error: %s\n", e.what());
    return 1;
  }
}
