// The paper's task interpreter: the task instruction and the first frame of every view ->
// the prompts the first-frame segmentation keeps in each view, the DABN task (when the model
// has several), and a rationale for the log. `omni-robot run`, `record` and `eval` build one
// from the config's task section before any device starts, and interpret once their cameras
// are open (only a backend that looks at images takes a first frame from each view).
//
//   task:
//     name: pick up the apple      # free text for the report (record: each episode's task attribute)
//     keep: [hand, apple]          # the prompts without an instruction or when no rule matches
//     instruction: pick up the red apple   # the task in words; --instruction TEXT overrides
//     interpreter:
//       backend: rules             # rules (task/rules_backend.h) | openai (task/openai_backend.h)
//       fallback: none             # none: a failed interpretation is an error (exit 1) | rules:
//                                  #   the rules answer instead, with a warning on stderr and the
//                                  #   reason in the interpretation (metrics.json)
//       rules: [...]               # the rules backend's table
//       openai: {...}              # the openai backend's endpoint (read only with backend: openai)
//
// Without an instruction the rules backend answers task.keep in every view and no task: a
// config of task {name, keep} runs as it always did. The task: policy.task (or --task), when
// given, wins over the interpreter's; else the interpreter's; else the model's first task.
// An answer naming a task the model does not have is a failure (a rules entry's: a
// ConfigError naming it), never used.
#pragma once

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/params.h"
#include "task/task_backend.h"
#include "task/task_interpretation.h"

namespace omni::robot {

class TaskInterpreter {
 public:
  // task: the config's task section; checks every key (ConfigError), the openai backend's API
  // key variable included.
  explicit TaskInterpreter(const Params& task);
  ~TaskInterpreter();

  const std::string& name() const { return name_; }  // task.name
  // Whether interpret() wants the first frame of every view.
  bool needs_frames() const;

  // views: the model's camera names; task_names: the model's (nullopt without a model: the
  // task is not checked); frames: the first frame per view when needs_frames(), else empty;
  // fixed_task: policy.task / --task ("" : none). Throws TaskInterpreterError when the
  // configured backend fails and there is no fallback, ConfigError for a bad rules entry.
  TaskInterpretation interpret(const std::vector<std::string>& views,
                               const std::optional<std::vector<std::string>>& task_names,
                               std::vector<cv::Mat> frames, const std::string& fixed_task);

 private:
  std::string name_;
  std::string instruction_;
  std::unique_ptr<TaskBackend> rules_;
  std::unique_ptr<TaskBackend> model_;  // the openai backend, or null: the rules answer
  bool fallback_to_rules_ = false;
};

}  // namespace omni::robot
