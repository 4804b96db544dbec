#include "task/task_interpreter.h"

#include <algorithm>
#include <cstdio>

#include "task/openai_backend.h"
#include "task/rules_backend.h"
#include "task/text.h"

namespace omni::robot {

namespace {

// The answer's task is one the model has (or there is no model to ask).
void check_task(const TaskAnswer& answer, const std::optional<std::vector<std::string>>& task_names) {
  if (answer.task.empty() || !task_names) return;
  if (std::find(task_names->begin(), task_names->end(), answer.task) != task_names->end()) return;
  const std::string problem = "the model has no task '" + answer.task + "' (its tasks: " +
                              (task_names->empty() ? std::string("none") : joined(*task_names)) + ")";
  if (!answer.task_key.empty()) throw ConfigError(answer.task_key + ": " + problem);
  throw TaskInterpreterError("the answer names a task the model does not have: " + problem);
}

TaskAnswer checked(TaskBackend& backend, const TaskRequest& request) {
  TaskAnswer answer = backend.interpret(request);
  check(answer.keep.size() == request.views.size(), "task interpreter: the answer does not cover every view");
  check_task(answer, request.task_names);
  return answer;
}

}  // namespace

TaskInterpreter::TaskInterpreter(const Params& task) {
  name_ = task.string("name", "");
  const std::vector<std::string> keep = task.strings("keep", {"hand"});
  instruction_ = trimmed(task.string("instruction", ""));
  const Params interpreter = task.child("interpreter");
  const std::string backend = interpreter.choice("backend", {"rules", "openai"}, "rules");
  fallback_to_rules_ = interpreter.choice("fallback", {"none", "rules"}, "none") == "rules";
  rules_ = std::make_unique<RulesBackend>(interpreter, keep);
  if (backend == "openai") {
    if (instruction_.empty()) {
      task.fail("instruction", "missing: the openai backend interprets an instruction (task.instruction or --instruction)");
    }
    model_ = std::make_unique<OpenAiBackend>(interpreter.child("openai"));
  } else {
    interpreter.child("openai");  // the openai backend's section: read only when it is used
  }
  interpreter.reject_unknown();
  task.reject_unknown();
}

TaskInterpreter::~TaskInterpreter() = default;

bool TaskInterpreter::needs_frames() const { return model_ && model_->needs_frames(); }

TaskInterpretation TaskInterpreter::interpret(const std::vector<std::string>& views,
                                              const std::optional<std::vector<std::string>>& task_names,
                                              std::vector<cv::Mat> frames, const std::string& fixed_task) {
  const TaskRequest request{instruction_, views, task_names, std::move(frames)};
  TaskInterpretation result;
  result.instruction = instruction_;
  result.views = views;
  TaskBackend& configured = model_ ? *model_ : *rules_;
  result.configured_backend = std::string(configured.name());
  TaskAnswer answer;
  try {
    answer = checked(configured, request);
    result.backend = result.configured_backend;
  } catch (const TaskInterpreterError& e) {
    const std::string who = "task interpreter (" + result.configured_backend + "): ";
    if (!fallback_to_rules_) throw TaskInterpreterError(who + e.what() + " (task.interpreter.fallback: none)");
    std::fprintf(stderr, "omni-robot: warning: %s%s; using the rules instead (task.interpreter.fallback: rules)\n",
                 who.c_str(), e.what());
    result.fell_back = true;
    result.fallback_reason = e.what();
    answer = checked(*rules_, request);
    result.backend = std::string(rules_->name());
  }
  result.keep = std::move(answer.keep);
  result.interpreted_task = answer.task;
  result.rationale = answer.rationale;
  if (!fixed_task.empty()) {
    result.task = fixed_task;
    result.task_source = "policy.task";
  } else if (!answer.task.empty()) {
    result.task = answer.task;
    result.task_source = "interpreter";
  } else if (task_names && !task_names->empty()) {
    result.task = task_names->front();
    result.task_source = "the model's first task";
  }
  return result;
}

}  // namespace omni::robot
