// What a task interpreter backend is asked and what it answers (task/task_interpreter.h
// runs them): from the instruction and the first frame of every view, the prompts the
// first-frame segmentation keeps in each view, the DABN task, and a rationale for the log.
// The backends: "rules" (task/rules_backend.h, offline keyword table) and "openai"
// (task/openai_backend.h, a vision-language model behind an OpenAI-compatible endpoint).
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omni/error.h"

namespace omni::robot {

// A failed interpretation: no answer in time, an HTTP error, a refusal, an answer that is
// not JSON or breaks the schema, a task the model does not have. The interpreter falls back
// to the rules on it when the config says so; a ConfigError is never one of these.
class TaskInterpreterError : public omni::Error {
 public:
  using omni::Error::Error;
};

struct TaskRequest {
  std::string instruction;                 // the task in words ("" : none given)
  std::vector<std::string> views;          // camera names, the model's view order
  // The model's task names; nullopt without a model (record, the scripted expert): then the
  // answer's task is recorded, not checked.
  std::optional<std::vector<std::string>> task_names;
  std::vector<cv::Mat> frames;             // the first BGR frame of every view (views order), or
                                           //   empty when the backend needs none
};

struct TaskAnswer {
  std::vector<std::vector<std::string>> keep;  // per view (request order): the prompts kept
  std::string task;                            // a DABN task name, "" for none
  std::string rationale;                       // one sentence for the log
  // The config key the task came from (a rules entry's "task"): a task the model does not have
  // is then a ConfigError naming it. Empty for a model's answer.
  std::string task_key;
};

class TaskBackend {
 public:
  virtual ~TaskBackend() = default;
  virtual std::string_view name() const = 0;
  virtual bool needs_frames() const = 0;
  // Throws TaskInterpreterError when no usable answer comes back.
  virtual TaskAnswer interpret(const TaskRequest& request) = 0;
};

}  // namespace omni::robot
